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
      required: [value, uncertainty, basis]
      properties:
        value: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
        uncertainty: {type: number, minimum: 0}
        basis: {type: string}
