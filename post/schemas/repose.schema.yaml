$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/repose.yaml
type: object
additionalProperties: false
required: [funnel, heap, calibration, analysis, cases]
$defs:
  positive: {type: number, exclusiveMinimum: 0}
  stage:
    type: object
    additionalProperties: false
    required: [rest_speed, max_time]
    properties:
      rest_speed: {$ref: "#/$defs/positive", description: m/s, mean particle speed counted as rest}
      min_time: {type: number, minimum: 0}
      max_time: {$ref: "#/$defs/positive"}
properties:
  funnel_capacity_particles:
    type: integer
    minimum: 1
    description: "particles of the heap's size set the funnel holds; a larger heap gets the top cone extended along its slope to hold its solid volume (post.funnel.extended_to_hold)"
  funnel:
    type: object
    additionalProperties: false
    required: [outlet_diameter, outlet_height, cones]
    properties:
      outlet_diameter: {$ref: "#/$defs/positive"}
      outlet_height: {$ref: "#/$defs/positive"}
      cones:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [top_diameter, height]
          properties:
            top_diameter: {$ref: "#/$defs/positive"}
            height: {$ref: "#/$defs/positive"}
      bands_per_cone: {type: integer, minimum: 1}
      segments: {type: integer, minimum: 8}
  heap:
    type: object
    additionalProperties: false
    required: [particle_diameters, contact, restitution_mapping, timestep, youngs_modulus_cap, neighbor_bins, insertion_clearance,
               min_insert_fraction, base_radius, chunk_time, snapshot_interval, fill, discharge]
    properties:
      particle_diameters: {type: array, minItems: 1, items: {$ref: "#/$defs/positive"}}
      contact:
        type: object
        additionalProperties: false
        required: [model, rolling]
        properties:
          model: {const: hertz, description: "hooke needs a characteristic velocity, not defined for heaps"}
          rolling: {enum: [epsd2, cdt, "off"]}
          cohesion: {enum: [sjkr, sjkr2]}
      restitution_mapping: {enum: [paper, calibrated]}
      timestep:
        type: object
        additionalProperties: false
        required: [rayleigh_fraction, rayleigh_limit, hertz_limit]
        properties:
          rayleigh_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
          rayleigh_limit: {type: number, exclusiveMinimum: 0, maximum: 1}
          hertz_limit: {type: number, exclusiveMinimum: 0, maximum: 1}
      youngs_modulus_cap: {type: ["number", "null"], exclusiveMinimum: 0}
      neighbor_bins: {enum: [cutoff, half_cutoff]}
      insertion_clearance: {type: number, minimum: 0}
      min_insert_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      base_radius: {$ref: "#/$defs/positive"}
      chunk_time: {$ref: "#/$defs/positive"}
      snapshot_interval: {$ref: "#/$defs/positive"}
      fill: {$ref: "#/$defs/stage"}
      discharge: {$ref: "#/$defs/stage"}
  analysis:
    type: object
    additionalProperties: false
    required: [disagreement_deg]
    properties:
      disagreement_deg: {$ref: "#/$defs/positive"}
  calibration:
    type: object
    additionalProperties: false
    required: [cases, rolling_friction_range, angle_tolerance_deg, max_evaluations]
    properties:
      cases: {type: array, items: {type: string}, uniqueItems: true}
      rolling_friction_range:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, minimum: 0}
      angle_tolerance_deg: {$ref: "#/$defs/positive"}
      max_evaluations: {type: integer, minimum: 2}
  cases:
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [id, composition]
      properties:
        id: {type: string, pattern: "^[A-Za-z0-9_.-]+$"}
        composition:
          type: object
          minProperties: 1
          additionalProperties: {type: number, minimum: 0, maximum: 1}
        measured: {type: string}
        overrides:
          type: object
          additionalProperties:
            type: object
            additionalProperties: false
            properties:
              density: {$ref: "#/$defs/positive"}
              youngs_modulus: {$ref: "#/$defs/positive"}
              poisson_ratio: {type: number, minimum: 0, maximum: 0.5}
              sliding_friction: {type: number, minimum: 0}
              rolling_friction: {type: number, minimum: 0}
