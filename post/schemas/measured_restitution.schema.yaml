$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/measured/restitution.yaml
type: object
additionalProperties: false
required: [source, drop_height_mm, bead_radius_mm, beads]
$defs:
  value:
    type: object
    additionalProperties: false
    required: [value, uncertainty, basis]
    properties:
      value: {type: number}
      uncertainty: {type: number, minimum: 0}
      basis: {type: string}
  positive_value:
    allOf:
      - $ref: "#/$defs/value"
      - properties: {value: {exclusiveMinimum: 0}}
properties:
  source: {type: string}
  drop_height_mm: {$ref: "#/$defs/positive_value"}
  bead_radius_mm: {$ref: "#/$defs/positive_value"}
  beads:
    type: object
    minProperties: 1
    additionalProperties:
      type: object
      additionalProperties: false
      required: [n_beads, drops_per_bead, rebound_mm]
      properties:
        n_beads: {type: integer, minimum: 1}
        drops_per_bead: {type: integer, minimum: 1}
        rebound_mm:
          type: object
          additionalProperties: false
          required: [value, sd_per_drop, reading_uncertainty, basis]
          properties:
            value: {type: number, exclusiveMinimum: 0}
            sd_per_drop: {type: number, minimum: 0}
            reading_uncertainty: {type: number, minimum: 0}
            basis: {type: string}
        alpha_stated: {$ref: "#/$defs/value"}
        zeta_text: {$ref: "#/$defs/value"}
        zeta_table1: {$ref: "#/$defs/value"}
