$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/equivalence.yaml
type: object
additionalProperties: false
required: [reference, bisect, powered, cases, alpha, margins, sweeps, pair_rules]
properties:
  reference:
    type: object
    description: entries of decks/repose.yaml's heap block replaced for the reference heaps
    additionalProperties: false
    properties:
      timestep:
        type: object
        additionalProperties: false
        properties:
          rayleigh_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
          rayleigh_limit: {type: number, exclusiveMinimum: 0, maximum: 1}
          hertz_limit: {type: number, exclusiveMinimum: 0, maximum: 1}
      youngs_modulus_cap: {type: ["number", "null"], exclusiveMinimum: 0}
      neighbor_bins: {enum: [cutoff, half_cutoff]}
  bisect:
    type: object
    additionalProperties: false
    minProperties: 1
    properties:
      rayleigh_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      youngs_modulus_cap: {type: number, exclusiveMinimum: 0}
  powered:
    type: object
    description: one shortcut setting and the cases its powered paired test runs on
    additionalProperties: false
    required: [cases]
    minProperties: 2
    maxProperties: 2
    properties:
      rayleigh_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      youngs_modulus_cap: {type: number, exclusiveMinimum: 0}
      neighbor_bins: {enum: [cutoff, half_cutoff]}
      cases: {type: array, minItems: 1, uniqueItems: true, items: {type: string}}
  cases: {type: array, minItems: 1, uniqueItems: true, items: {type: string}}
  alpha: {type: number, exclusiveMinimum: 0, maximum: 0.5}
  margins:
    type: object
    additionalProperties: false
    required: [angle_slicing_deg, angle_conefit_deg, angle_lab_deg, apex_height_mm, base_radius_mm, rolled_off_fraction,
               scattered_fraction, Cs_plan_view, Cs_volume]
    properties:
      angle_slicing_deg: {type: number, exclusiveMinimum: 0}
      angle_conefit_deg: {type: number, exclusiveMinimum: 0}
      angle_lab_deg: {type: number, exclusiveMinimum: 0}
      apex_height_mm: {type: number, exclusiveMinimum: 0}
      base_radius_mm: {type: number, exclusiveMinimum: 0}
      rolled_off_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      scattered_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      Cs_plan_view: {type: number, exclusiveMinimum: 0}
      Cs_volume: {type: number, exclusiveMinimum: 0}
  pair_rules:
    type: object
    additionalProperties: false
    required: [case, rules]
    properties:
      case: {type: string}
      rules:
        type: array
        minItems: 1
        items: {enum: [min, max, mean, geometric_mean, harmonic_mean]}
  sweeps:
    type: object
    additionalProperties: false
    required: [case, rayleigh_fraction, youngs_modulus_cap, observables]
    properties:
      case: {type: string}
      rayleigh_fraction: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 1}}
      youngs_modulus_cap: {type: array, items: {type: number, exclusiveMinimum: 0}}
      observables:
        type: array
        minItems: 1
        items: {enum: [angle_slicing_deg, angle_conefit_deg, angle_lab_deg, apex_height_mm, base_radius_mm, sand_fraction_inner,
                       sand_fraction_outer, Cs_plan_view, Cs_volume]}
