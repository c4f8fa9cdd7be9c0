$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/materials.yaml
type: object
additionalProperties: false
required: [gravity, materials, pair_rules, pairs]
$defs:
  fraction: {type: number, minimum: 0}
  rule: {enum: [mean, geometric_mean, harmonic_mean, min, max]}
properties:
  gravity: {type: number, exclusiveMinimum: 0, description: m/s2}
  materials:
    type: object
    minProperties: 1
    properties:
      wall:
        type: object
        additionalProperties: false
        required: [poisson_ratio]
        oneOf:
          - required: [youngs_modulus]
          - required: [stiffness, stiffness_reading]
        properties:
          youngs_modulus: {type: number, exclusiveMinimum: 0, description: Pa}
          stiffness: {type: number, exclusiveMinimum: 0, description: "Table 1's k_w, read by stiffness_reading"}
          stiffness_reading:
            enum: [youngs_modulus, pfc_contact_stiffness]
            description: "youngs_modulus: k_w in Pa; pfc_contact_stiffness: k_w in N/m, Young's modulus k_w / (4 R)"
          poisson_ratio: {type: number, minimum: 0, maximum: 0.5}
          sliding_friction: {$ref: "#/$defs/fraction"}
          rolling_friction: {$ref: "#/$defs/fraction", description: "one particle-wall value for every particle"}
          rolling_friction_factor:
            type: number
            minimum: 0
            description: particle-wall rolling friction as a multiple of the particle's own value
    additionalProperties:
      type: object
      additionalProperties: false
      required: [youngs_modulus, poisson_ratio]
      properties:
        density: {type: number, exclusiveMinimum: 0, description: kg/m3}
        youngs_modulus: {type: number, exclusiveMinimum: 0, description: Pa}
        poisson_ratio: {type: number, minimum: 0, maximum: 0.5}
        sliding_friction: {$ref: "#/$defs/fraction"}
        rolling_friction: {$ref: "#/$defs/fraction"}
        cohesion_energy_density: {type: number, minimum: 0, description: J/m3 (cohesion sjkr)}
  pair_rules:
    type: object
    additionalProperties: false
    properties:
      restitution: {$ref: "#/$defs/rule"}
      sliding_friction: {$ref: "#/$defs/rule"}
      rolling_friction: {$ref: "#/$defs/rule"}
      cohesion_energy_density: {$ref: "#/$defs/rule"}
  pairs:
    type: array
    items:
      type: object
      additionalProperties: false
      required: [between]
      properties:
        between: {type: array, items: {type: string}, minItems: 2, maxItems: 2}
        restitution: {type: number, exclusiveMinimum: 0.05, maximum: 1}
        sliding_friction: {$ref: "#/$defs/fraction"}
        rolling_friction: {$ref: "#/$defs/fraction"}
        cohesion_energy_density: {type: number, minimum: 0}
