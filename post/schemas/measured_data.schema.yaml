$schema: "https://json-schema.org/draft/2020-12/schema"
title: measured data (decks/measured/<dataset>.yaml)
# Structure and types only. Studies, observables, conditions, units and physical ranges are
# the catalogue of post/measured.py (STUDIES, OBSERVABLES, CONDITIONS, UNITS), checked after
# this schema: one place for them, and messages that name the measurement.
type: object
additionalProperties: false
required: [dataset, source, measurements]
properties:
  dataset: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$", description: "a name usable in a path"}
  source: {type: string, minLength: 1}
  heap_particles:
    type: integer
    minimum: 10
    description: "grains in a measured heap (a synthetic dataset's simulated heaps); absent: not stated, taken as far larger than its grains"
  measurements:
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [study, observable, conditions, uncertainty, unit]
      properties:
        study: {type: string}
        observable: {type: string}
        conditions:
          type: object
          additionalProperties: {type: [number, string]}
        value: {type: number, description: "in unit; optional when uncertainty lists the replicates"}
        uncertainty:
          # a standard uncertainty (positive number), or the replicates (a list of >= 2 numbers)
          type: [number, array]
          exclusiveMinimum: 0
          minItems: 2
          items: {type: number}
        unit: {type: string}
        basis: {type: string, description: "where the value and its uncertainty come from"}
      # value may be left out only when the replicates are given (it is then their mean)
      if: {properties: {uncertainty: {type: number}}}
      then: {required: [value]}
