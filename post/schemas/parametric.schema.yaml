$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/parametric.yaml
type: object
additionalProperties: false
required: [ingredient, table3, density_friction]
$defs:
  properties:
    type: object
    additionalProperties: false
    properties:
      density: {type: number, exclusiveMinimum: 0}
      damping_ratio: {type: number, minimum: 0, exclusiveMaximum: 0.69, description: "zeta >= 0.69 means e <= 0.05, which LIGGGHTS rejects"}
      youngs_modulus: {type: number, exclusiveMinimum: 0}
      poisson_ratio: {type: number, minimum: 0, maximum: 0.5}
      rolling_friction: {type: number, minimum: 0}
      sliding_friction: {type: number, minimum: 0}
properties:
  ingredient:
    allOf:
      - $ref: "#/$defs/properties"
      - required: [density, damping_ratio, youngs_modulus, poisson_ratio, rolling_friction, sliding_friction]
  table3:
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [id, A, B]
      properties:
        id: {type: string, pattern: "^[A-Za-z0-9_.-]+$"}
        A: {$ref: "#/$defs/properties"}
        B: {$ref: "#/$defs/properties"}
  density_friction:
    type: object
    additionalProperties: false
    required: [density_ratios, sliding_frictions]
    properties:
      density_ratios: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0}}
      sliding_frictions: {type: array, minItems: 1, items: {type: number, minimum: 0}}
  stiffness_check:
    type: object
    additionalProperties: false
    required: [case]
    properties:
      case: {type: string, description: a Table 3 case id}
  paper:
    type: object
    additionalProperties: false
    properties:
      Cs:
        type: object
        description: the paper's Cs (fraction) per Table 3 case id
        additionalProperties: {type: number, minimum: -1, maximum: 1}
  claim_margins:
    type: object
    additionalProperties: false
    description: margins (Cs as a fraction) of the equivalence tests of the claims of no effect
    properties:
      marginal: {type: number, exclusiveMinimum: 0, description: a Table 3 case other than density against identical ingredients}
      stiffness: {type: number, exclusiveMinimum: 0, description: Cs at a stiffness factor against the grid's factor}
      paper: {type: number, exclusiveMinimum: 0, description: a case against the paper's Cs}
