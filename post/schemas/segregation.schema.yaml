$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/segregation.yaml
type: object
additionalProperties: false
required: [case, sand_material, cut_fraction, dip, render_size]
properties:
  case: {type: string}
  sand_material: {type: string}
  cut_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
  dip:
    type: object
    additionalProperties: false
    required: [threshold, background]
    properties:
      threshold:
        oneOf:
          - {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          - {const: otsu}
      background: {enum: [blue, hue]}
  render_size: {type: integer, minimum: 200, maximum: 4000}
