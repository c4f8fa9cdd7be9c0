$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/scales/<scale>.yaml
type: object
additionalProperties: false
required: [scale, restitution, repose, segregation, parametric, equivalence, diagnosis]
properties:
  scale: {type: string, pattern: "^[a-z0-9_-]+$"}
  restitution:
    type: object
    additionalProperties: false
    required: [zeta_points]
    properties:
      zeta_points: {type: integer, minimum: 2}
  repose:
    type: object
    additionalProperties: false
    required: [particles, seeds, ranks, size_study]
    properties:
      size_study:
        type: object
        additionalProperties: false
        required: [case, particles, seeds]
        properties:
          case: {type: string}
          particles: {type: array, minItems: 2, items: {type: integer, minimum: 10}}
          seeds: {type: integer, minimum: 1}
      particles: {type: integer, minimum: 10}
      seeds: {type: integer, minimum: 1}
      ranks: {type: integer, minimum: 1, maximum: 2}
  segregation:
    type: object
    additionalProperties: false
    required: [seeds]
    properties:
      seeds: {type: integer, minimum: 2, description: mixture heaps analysed (seeds 0..n-1; the first are shared with the repose study)}
  parametric:
    type: object
    additionalProperties: false
    required: [particles, seeds, ranks, stiffness_scale, stiffness_check]
    properties:
      particles: {type: integer, minimum: 10}
      seeds: {type: integer, minimum: 2, description: replicate heaps per configuration (a 95 % interval needs two)}
      ranks: {type: integer, minimum: 1, maximum: 2, description: MPI ranks per heap; 1 runs two heaps side by side on 2 cores}
      stiffness_scale: {type: number, exclusiveMinimum: 0, maximum: 1, description: factor on every ingredient modulus (1 = the paper's)}
      stiffness_check:
        type: array
        description: factors at which decks/parametric.yaml's stiffness_check case is repeated (empty = no check)
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
  equivalence:
    type: object
    additionalProperties: false
    required: [seeds, margin_factor, sweep_seeds, pair_rule_seeds, powered_seeds]
    properties:
      seeds: {type: integer, minimum: 2, description: paired seeds per case (a paired interval needs two)}
      margin_factor: {type: number, minimum: 1, description: decks/equivalence.yaml's margins times this (wider for heaps too small to have a slope)}
      sweep_seeds: {type: integer, minimum: 2, description: seeds per value of the sweeps (the first reference seeds; no larger than seeds)}
      pair_rule_seeds: {type: integer, minimum: 2, description: "seeds 0 to pair_rule_seeds - 1 of each unlike-pair rule (decks/equivalence.yaml, pair_rules), paired with the reference heaps of the same seeds; its pair count chosen from results/equivalence/pair_rules_power.csv"}
      powered_seeds: {type: integer, minimum: 4, description: "the powered test (decks/equivalence.yaml, powered) pairs seeds from `seeds` (the pilots' seeds, left out) to powered_seeds - 1; its pair count chosen from results/equivalence/power.csv"}
  diagnosis:
    type: object
    additionalProperties: false
    required: [particles, heap_amount, seeds, design_heap_seeds, ranks, design_points, replicates, heap_proposals, in_default_target]
    properties:
      particles: {type: integer, minimum: 10, description: per heap of the diagnosis (its baseline, design and synthetic data), counted in the studies' size set}
      heap_amount: {enum: [solid_volume, particle_count], description: "what a heap keeps when a candidate changes the particle sizes (size_ratio, polydispersity): the solid volume of `particles` particles of the studies' size set (one funnel load, as the laboratory pours) or the particle count"}
      seeds: {type: integer, minimum: 2, description: seeds of the baseline, at every measured condition (a spread needs two); a drop design point runs them all}
      design_heap_seeds: {type: integer, minimum: 1, description: "heaps per spaced design point (seeds 0 to n - 1, at most seeds): the surrogate pools the seed noise of the replicated baseline with its lack of fit, so 1 is a design"}
      ranks: {type: integer, minimum: 1, maximum: 2, description: MPI ranks per heap}
      design_points: {type: integer, minimum: 4, description: "points spaced over each candidate's range, the baseline added unless it is one of them (a quadratic surrogate and its lack-of-fit test need 4)"}
      replicates: {type: integer, minimum: 2, description: simulations averaged into one synthetic measured value (the laboratory's repetitions)}
      heap_proposals: {type: boolean, description: simulate decks/diagnosis.yaml's proposed rubber fractions for next_measurement (heaps; drops always)}
      in_default_target: {type: boolean, description: "the default target (snakemake --cores 2) also diagnoses the paper's data (decks/measured/paper.yaml) against every candidate; false where the scale's heaps have no slope"}
      ranges:
        type: object
        description: "candidate -> [low, high]: a narrower range at this scale, inside decks/extensions.yaml's and holding the baseline (a scale whose heaps lose their slope over part of a range)"
        additionalProperties:
          type: array
          minItems: 2
          maxItems: 2
          items: {type: number}
      size_check_particles:
        type: [integer, "null"]
        minimum: 10
        description: the baseline's heaps again at this particle count (null - no check); a discrepancy gone there is a finite-size artefact, not a cause
      size_series:
        type: [array, "null"]
        minItems: 3
        uniqueItems: true
        items: {type: integer, minimum: 10}
        description: "finite heap size: the baseline's heaps at these particle counts (the scale's own among them), extrapolated in 1/N to the laboratory's heap (post.finite_size); null - the size check alone"
      size_series_seeds:
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 0}
        description: "the seeds of the heaps at each size_series count above the scale's own (whose heaps are the baseline's, with its seeds): the replicates at the scale's size give the seed noise; null - the baseline's seeds at every size"
      heap_ranks:
        type: array
        description: "single heaps run on more ranks than `ranks` (a heap that would outlast a run of a few hours on one): each entry names a composition and a particle count; every other heap keeps `ranks`, so its deck (and its bank key) is unchanged. A heap of more ranks than one runs alone, its ranks taking the workers' places"
        items:
          type: object
          additionalProperties: false
          required: [rubber_fraction, particles, ranks]
          properties:
            rubber_fraction: {type: number, minimum: 0, maximum: 1, description: the heap's rubber volume fraction}
            particles: {type: integer, minimum: 10, description: the heap's particle count (of the studies' size set)}
            ranks: {type: integer, minimum: 1, maximum: 2, description: MPI ranks of that heap}
