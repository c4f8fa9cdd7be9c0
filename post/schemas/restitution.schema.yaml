$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/restitution.yaml
type: object
additionalProperties: false
required: [drop_test, calibration, sweep]
$defs:
  positive: {type: number, exclusiveMinimum: 0}
  contact_model: {enum: [hertz, hooke]}
properties:
  drop_test:
    type: object
    additionalProperties: false
    required: [bead_radius, drop_height, timestep, rayleigh_limit, samples_per_contact, chunk_time, max_time, contact]
    properties:
      bead_radius: {$ref: "#/$defs/positive", description: m}
      drop_height: {$ref: "#/$defs/positive", description: m, bead centre above the base}
      timestep:
        type: object
        additionalProperties: false
        required: [rayleigh_fraction, contact_fraction]
        properties:
          rayleigh_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
          contact_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      rayleigh_limit: {type: number, exclusiveMinimum: 0, maximum: 1}
      samples_per_contact: {type: integer, minimum: 2}
      chunk_time: {$ref: "#/$defs/positive"}
      max_time: {$ref: "#/$defs/positive"}
      contact:
        type: object
        additionalProperties: false
        required: [model, rolling]
        properties:
          model: {$ref: "#/$defs/contact_model"}
          rolling: {enum: [epsd2, cdt, "off"]}
  calibration:
    type: object
    additionalProperties: false
    required: [mappings, xtol, cases]
    properties:
      mappings:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [paper, calibrated]}
      xtol: {$ref: "#/$defs/positive"}
      cases:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [id, material, measured]
          properties:
            id: {type: string, pattern: "^[A-Za-z0-9_.-]+$"}
            material: {type: string}
            measured: {type: string}
            mapping: {enum: [paper, calibrated], description: restrict this case to one mapping}
  sweep:
    type: object
    additionalProperties: false
    required: [zeta_min, zeta_max, friction, series]
    properties:
      friction:
        type: object
        additionalProperties: false
        required: [sliding_friction, rolling_friction]
        properties:
          sliding_friction: {type: number, minimum: 0}
          rolling_friction: {type: number, minimum: 0}
      zeta_min: {type: number, minimum: 0, exclusiveMaximum: 0.69}
      zeta_max: {type: number, minimum: 0, exclusiveMaximum: 0.69, description: "zeta >= 0.69 means e <= 0.05, which LIGGGHTS rejects"}
      series:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [id, contact_model, density, poisson_ratio]
          oneOf:
            - required: [youngs_modulus]
            - required: [shear_modulus]
          properties:
            id: {type: string, pattern: "^[A-Za-z0-9_.-]+$"}
            contact_model: {$ref: "#/$defs/contact_model"}
            density: {$ref: "#/$defs/positive"}
            youngs_modulus: {$ref: "#/$defs/positive"}
            shear_modulus: {$ref: "#/$defs/positive"}
            poisson_ratio: {type: number, minimum: 0, maximum: 0.5}
