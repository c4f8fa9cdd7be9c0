$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/extensions.yaml
description: candidate extensions of the measured-data diagnosis (post/extensions.py)
type: object
additionalProperties: false
required: [candidates]
properties:
  candidates:
    type: object
    minProperties: 1
    additionalProperties:
      type: object
      additionalProperties: false
      required: [baseline, range, change]
      properties:
        baseline:
          description: "the parameter's value in the studies' model: a number, or `tables` (the tables' value, for a materials or heap_span change)"
          oneOf:
            - {type: number}
            - {const: tables}
        range:
          type: array
          minItems: 2
          maxItems: 2
          items: {type: number}
          description: "[low, high] searched by the diagnosis"
        change:
          type: object
          additionalProperties: false
          minProperties: 1
          properties:
            materials:
              oneOf:
                - {type: string}
                - {type: array, minItems: 1, items: {type: string}}
              description: "path(s) in decks/materials.yaml; pairs[a,b].prop for an explicit pair value"
            heap_span: {type: string, description: "a size list of decks/repose.yaml heap, stretched about its mean"}
            model: {type: string, description: "a model feature of post/extensions.py MODEL_FEATURES"}
            contact:
              type: object
              additionalProperties: {type: string}
              description: contact-model keywords switched on when the value differs from the baseline
