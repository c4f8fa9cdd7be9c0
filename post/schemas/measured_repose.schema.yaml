$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/measured/repose.yaml
type: object
additionalProperties: false
required: [source, angles_deg]
properties:
  source: {type: string}
  angles_deg:
    type: object
    additionalProperties:
      type: object
      additionalProperties: false
      required: [value, uncertainty, operator, basis]
      properties:
        value: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
        # how the value was read off the heap: lab = atan(2H/D) from height and two diameters
        # (post.repose.ruler_reading), slicing = the paper's circle slicing, conefit = a fitted cone
        operator: {enum: [lab, slicing, conefit]}
        uncertainty: {type: number, minimum: 0}
        basis: {type: string}
