$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/measured/segregation.yaml
type: object
additionalProperties: false
required: [source, measured, simulated]
$defs:
  value:
    type: object
    additionalProperties: false
    required: [value, uncertainty, basis]
    properties:
      value: {type: number, minimum: 0, maximum: 1}
      uncertainty: {type: number, minimum: 0}
      basis: {type: string}
  fractions:
    type: object
    additionalProperties: false
    required: [sand_fraction_inner, sand_fraction_outer]
    properties:
      sand_fraction_inner: {$ref: "#/$defs/value"}
      sand_fraction_outer: {$ref: "#/$defs/value"}
properties:
  source: {type: string}
  measured: {$ref: "#/$defs/fractions"}
  simulated: {$ref: "#/$defs/fractions"}
