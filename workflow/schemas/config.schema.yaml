$schema: "http://json-schema.org/draft-07/schema#"
description: >
  Config of the reproduction pipeline. Every key of the main sections is required and unknown keys are
  errors, like the solver's scene files (docs/scene.md): a typo must stop Snakemake before any job,
  naming the key. The optional sections and keys (validation, accuracy_cost, resources, author,
  claims.roles) take every key they do not give from the `default:` entries here: the Snakefile
  validates with set_default=True, so the defaults live in this file alone.
type: object
additionalProperties: false
required: [run, solver, systems, h_o, scene, sampling, snapshot, coarse_graining, figures, claims, report]

definitions:
  nonneg: {type: number, minimum: 0}
  positive: {type: number, exclusiveMinimum: 0}
  posint: {type: integer, minimum: 1}
  friction: {type: number, minimum: 0, maximum: 10}
  # a surface's own contact law (docs/scene.md, format 2): each key it lacks is contact:'s
  k_n: {$ref: "#/definitions/positive", description: "optional; its own normal stiffness (default: contact.k_n)"}
  gamma_n: {$ref: "#/definitions/nonneg", description: "optional; its own normal damping (default: contact.gamma_n)"}
  k_t: {$ref: "#/definitions/nonneg", description: "optional; its own tangential stiffness (default: contact.k_t)"}
  gamma_t: {$ref: "#/definitions/nonneg", description: "optional; its own tangential damping (default: contact.gamma_t)"}
  surface:
    type: object
    additionalProperties: false
    required: [mu]
    properties:
      mu: {$ref: "#/definitions/friction"}
      k_n: {$ref: "#/definitions/k_n"}
      gamma_n: {$ref: "#/definitions/gamma_n"}
      k_t: {$ref: "#/definitions/k_t"}
      gamma_t: {$ref: "#/definitions/gamma_t"}
      motion:
        type: object
        additionalProperties: false
        required: [amplitude, frequency]
        description: "optional, the base only (the solver refuses it elsewhere): a vibrating base, u(t) = amplitude sin(2 pi frequency t) along its normal (docs/scene.md)"
        properties:
          amplitude: {$ref: "#/definitions/nonneg"}
          frequency: {$ref: "#/definitions/positive"}
  front_rear:
    type: object
    additionalProperties: false
    description: "optional; the front or rear wall's own contact law (its mu: systems.<walls>.front/rear)"
    properties:
      k_n: {$ref: "#/definitions/k_n"}
      gamma_n: {$ref: "#/definitions/gamma_n"}
      k_t: {$ref: "#/definitions/k_t"}
      gamma_t: {$ref: "#/definitions/gamma_t"}
  system:
    type: object
    additionalProperties: false
    required: [count, front, rear]
    properties:
      count: {$ref: "#/definitions/posint", description: grains in the silo}
      front: {$ref: "#/definitions/friction", description: friction of the front wall (z = 0)}
      rear: {$ref: "#/definitions/friction", description: friction of the rear wall (z = t)}
      label: {type: string, description: "its name in the figures and the report (default: smooth walls, rough walls, else the system's name)"}
      scene:
        type: object
        additionalProperties: false
        description: >
          optional; keys of the config's `scene:` section this system changes, deep-merged over it
          (e.g. {contact: {mu: 0.2}}); every scene key but grains.count, surfaces.front.mu and
          surfaces.rear.mu (the system's own keys), obstacle.h_o (h_o) and name (run). The solver's check refuses an unknown key,
          naming systems.<name>.scene.<key>.
        properties:
          grains: {type: object}
          silo: {type: object}
          recirculation: {type: object}
          surfaces: {type: object}
          obstacle: {type: object}
          contact: {type: object}
          gravity: {$ref: "#/definitions/positive"}
          integration: {type: object}
          fill: {type: object}
          equilibrate: {type: object}
          sample: {type: object}
          output: {type: object}
  system_name:
    type: string
    pattern: "^[A-Za-z][A-Za-z0-9_-]*$"
  role:
    anyOf: [{$ref: "#/definitions/system_name"}, {type: "null"}]

properties:
  report:
    type: object
    additionalProperties: false
    required: [validation, accuracy_cost]
    description: what REPORT.md includes beyond the figures and claims (each adds its simulations to the DAG)
    properties:
      validation: {type: boolean, description: "the cross-validation against LAMMPS (validation.smk)"}
      accuracy_cost: {type: boolean, description: "what accuracy costs in time (accuracy.smk)"}
      claim3_study: {type: boolean, default: false, description: "claim 3 at every placement: the smooth role's deficit 1 - Q/Q_n at each h_o, decided in its own family (analysis/claim3_study.py; config/claim3.yaml); no simulations of its own"}
      publish: {type: string, default: "", description: "a folder (relative to the working directory) the publish rule copies REPORT.md, the figures as PNG and the tables as CSV into (workflow/rules/publish.smk); empty: none"}
  validation:
    type: object
    additionalProperties: false
    default: {}
    description: optional; the LAMMPS cross-validation (workflow/rules/validation.smk)
    properties:
      count_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.3,
                       description: "grains as a fraction of systems.<walls>.count (a lower fill)"}
      top_y: {$ref: "#/definitions/positive", default: 150, description: top of the periodic box of the reduced silo}
      runs:
        description: "[walls, h_o] pairs both engines run"
        default: [[smooth, none], [smooth, 5], [rough, none], [rough, 5]]
        type: array
        minItems: 1
        items:
          type: array
          minItems: 2
          maxItems: 2
          items: [{$ref: "#/definitions/system_name"}, {anyOf: [{const: none}, {$ref: "#/definitions/nonneg"}]}]
      sets: {type: integer, minimum: 2, default: 5, description: sample sets per engine and run}
      frames: {$ref: "#/definitions/posint", default: 100, description: frames per set}
      frame_interval: {anyOf: [{type: "null"}, {$ref: "#/definitions/posint"}], default: null,
                       description: "steps between frames; null: the scene's (scene.sample.frame_interval)"}
      lammps_ranks: {$ref: "#/definitions/posint", default: 1, description: MPI ranks for LAMMPS}
      nsigma: {$ref: "#/definitions/positive", default: 2.0, description: agreement threshold in combined standard errors}
  accuracy_cost:
    type: object
    additionalProperties: false
    default: {}
    description: optional; what accuracy costs in time (workflow/rules/accuracy.smk)
    properties:
      reference:
        type: object
        additionalProperties: false
        required: [system, h_o]
        default: {system: smooth, h_o: 5}
        description: the run of the main DAG the knobs are compared with
        properties:
          system: {$ref: "#/definitions/system_name"}
          h_o: {anyOf: [{const: none}, {$ref: "#/definitions/nonneg"}]}
      dt: {type: array, items: {$ref: "#/definitions/positive"}, default: [5.0e-5, 2.0e-4], description: time steps (simulated)}
      k_n: {type: array, items: {$ref: "#/definitions/positive"}, default: [1.0e+5, 1.0e+4],
            description: "stiffnesses, dt scaled to keep the collision resolved (simulated)"}
      fill: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 1}, default: [0.43, 0.7],
             description: "fill: grains as a fraction of the reference's (simulated)"}
      frames: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 1}, default: [0.1, 0.25, 0.5],
               description: "the first fraction of each set's frames (analysis)"}
      interval: {type: array, items: {type: integer, minimum: 2}, default: [2, 5], description: "every m-th frame (analysis)"}
      w: {type: array, items: {$ref: "#/definitions/positive"}, default: [0.5, 2.0], description: "coarse-graining widths (analysis)"}
      targets: {type: array, minItems: 1, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1},
                default: [0.10, 0.03, 0.01],
                description: "target total relative uncertainties on Q and v_c the decision finds the cheapest settings for (analysis/accuracy.py)"}
  resources:
    type: object
    additionalProperties: false
    default: {}
    description: >
      optional; the cost model behind every rule's `resources:` (mem_mb, runtime in minutes: what a
      cluster job asks for; workflow/rules/common.smk). A job is given
      overhead_minutes + margin x (its estimated seconds) / 60. Raise the rates for slower nodes.
    properties:
      solver_ns_per_particle_step:
        {$ref: "#/definitions/positive", default: 150,
         description: "our solver, one thread: 62-70 ns measured on one idle core at paper scale (docs/performance.md), ~2x for a shared or slower core"}
      lammps_ns_per_particle_step:
        {$ref: "#/definitions/positive", default: 350, description: "LAMMPS, one rank: 113-149 ns measured (docs/performance.md), ~2.5x"}
      analysis_ms_per_frame:
        {$ref: "#/definitions/positive", default: 20, description: "coarse graining one frame of the exit region (an upper bound from the default run's analysis jobs)"}
      margin: {type: number, minimum: 1, default: 1.5, description: factor on every estimated time}
      overhead_minutes: {$ref: "#/definitions/positive", default: 5, description: start-up, reading and writing of a job}
      solver_mem_mb: {$ref: "#/definitions/positive", default: 200, description: "a solver job's memory: this ..."}
      solver_kb_per_grain: {$ref: "#/definitions/positive", default: 10,
                            description: "... plus this per grain (max RSS measured: 30-48 MB at 18 860 grains, ~2.5 kB per grain)"}
      analysis_mem_mb: {$ref: "#/definitions/positive", default: 1000, description: "analysis, figures, report, LAMMPS conversion (132 MB measured)"}
      build_mem_mb: {$ref: "#/definitions/positive", default: 1500, description: "per compile job of build_solver (g++ on Eigen)"}
      build_minutes: {$ref: "#/definitions/positive", default: 30, description: build_solver from scratch}
  run:
    type: string
    pattern: "^[A-Za-z0-9_.-]+$"
    description: results/<run>/, logs/<run>/, benchmarks/<run>/
  solver:
    type: object
    additionalProperties: false
    required: [threads, build_type, build_jobs]
    properties:
      threads: {$ref: "#/definitions/posint"}
      build_type: {enum: [Release, RelWithDebInfo, Debug]}
      build_jobs: {$ref: "#/definitions/posint"}
  systems:
    type: object
    minProperties: 1
    description: >
      the simulated systems by name, in the order of the figures and tables: grain count, front/rear
      wall friction, an optional label and scene overrides. Each runs every h_o and no obstacle. The
      name is the path wildcard (results/<run>/.../walls=<name>/): a letter, then letters, digits, _ or -.
      The paper's are smooth and rough; the claims take theirs from claims.roles.
    propertyNames: {$ref: "#/definitions/system_name"}
    additionalProperties: {$ref: "#/definitions/system"}
  author:
    default: null
    description: >
      optional; the person responsible for the sample sets (h5md/author, docs/output-format.md):
      "Name <email>", "Name" or {name, email}, given to every job as H5MD_AUTHOR (and H5MD_EMAIL).
      null: the solver takes the full name of the user's passwd entry (or $H5MD_AUTHOR if set).
    anyOf:
      - {type: "null"}
      - {type: string, minLength: 1}
      - type: object
        additionalProperties: false
        required: [name]
        properties:
          name: {type: string, minLength: 1}
          email: {type: string, minLength: 1}
  h_o:
    type: array
    minItems: 1
    uniqueItems: true
    items: {$ref: "#/definitions/positive"}
    description: obstacle placements in d; the no-obstacle reference is always run
  scene:
    type: object
    additionalProperties: false
    required: [grains, silo, recirculation, surfaces, obstacle, contact, gravity, integration, fill,
               equilibrate, sample, output]
    properties:
      grains:
        type: object
        additionalProperties: false
        required: [diameter_min, diameter_max, density, seed]
        properties:
          diameter_min: {$ref: "#/definitions/positive"}
          diameter_max: {$ref: "#/definitions/positive"}
          density: {$ref: "#/definitions/positive"}
          seed: {type: integer, minimum: 0}
      silo:
        type: object
        additionalProperties: false
        required: [width, thickness, aperture]
        properties:
          width: {$ref: "#/definitions/positive"}
          thickness: {$ref: "#/definitions/positive"}
          aperture: {$ref: "#/definitions/positive"}
      recirculation:
        type: object
        additionalProperties: false
        required: [exit_y, top_y]
        properties:
          exit_y: {type: number, exclusiveMaximum: 0}
          top_y: {$ref: "#/definitions/positive"}
      surfaces:
        type: object
        additionalProperties: false
        description: >
          the scene's surfaces (docs/scene.md, format 2; replaces walls: side/base): left (x = -W/2),
          right (x = +W/2) and base (y = 0, with the aperture) each with its mu and optionally its own
          k_n, gamma_n, k_t, gamma_t; front and rear take their mu from systems.<walls>.front/rear and
          may give the others here
        required: [left, right, base]
        properties:
          front: {$ref: "#/definitions/front_rear"}
          rear: {$ref: "#/definitions/front_rear"}
          left: {$ref: "#/definitions/surface"}
          right: {$ref: "#/definitions/surface"}
          base: {$ref: "#/definitions/surface"}
      obstacle:
        type: object
        additionalProperties: false
        required: [diameter, h_o_reference, bump_diameter, mu]
        properties:
          shape: {enum: [circle, triangle_up, triangle_down, bar], default: circle,
                  description: "the outline's shape, the outer envelope of the bumps (docs/scene.md)"}
          diameter: {$ref: "#/definitions/positive", description: "d_o: the width across x before rotation (circle: diameter; triangle: side; bar: length)"}
          height: {$ref: "#/definitions/positive", description: "bar only (required for bar; the solver refuses it for the other shapes)"}
          h_o_reference: {enum: [lowest_point, centre]}
          rotation: {type: number, default: 0, description: "degrees about z, counter-clockwise, about the centre"}
          bump_diameter: {$ref: "#/definitions/positive"}
          mu: {$ref: "#/definitions/friction"}
          k_n: {$ref: "#/definitions/k_n"}
          gamma_n: {$ref: "#/definitions/gamma_n"}
          k_t: {$ref: "#/definitions/k_t"}
          gamma_t: {$ref: "#/definitions/gamma_t"}
      contact:
        type: object
        additionalProperties: false
        required: [k_n, gamma_n, k_t, gamma_t, mu]
        properties:
          # the solver's registered laws (silo check --format json: laws; tests/python/test_laws.py)
          law: {enum: [linear_spring_dashpot, hertz_history],
                description: "optional; the contact law (docs/scene.md): linear_spring_dashpot (the paper's, when absent) or hertz_history (LAMMPS's gran/hertz/history)"}
          impact_speed: {$ref: "#/definitions/positive",
                         description: "hertz_history only (required there): the normal impact speed its collision time and restitution are quoted at (the dt check)"}
          k_n: {$ref: "#/definitions/positive"}
          gamma_n: {$ref: "#/definitions/nonneg"}
          k_t: {$ref: "#/definitions/nonneg"}
          gamma_t: {$ref: "#/definitions/nonneg"}
          mu: {$ref: "#/definitions/friction"}
      gravity: {$ref: "#/definitions/positive"}
      integration:
        type: object
        additionalProperties: false
        required: [dt, min_steps_per_collision, skin, max_overlap]
        properties:
          dt: {$ref: "#/definitions/positive"}
          min_steps_per_collision: {$ref: "#/definitions/positive"}
          skin: {$ref: "#/definitions/positive"}
          max_overlap: {$ref: "#/definitions/positive"}
      fill:
        type: object
        additionalProperties: false
        required: [kinetic_energy_per_grain, max_time]
        properties:
          kinetic_energy_per_grain: {$ref: "#/definitions/positive"}
          max_time: {$ref: "#/definitions/positive"}
          max_grain_speed: {$ref: "#/definitions/positive"}   # optional (docs/scene.md)
      equilibrate:
        type: object
        additionalProperties: false
        required: [criterion, time, window, windows, tolerance, max_time]
        properties:
          criterion: {enum: [steady_flow, fixed_time]}
          time: {$ref: "#/definitions/nonneg"}
          window: {$ref: "#/definitions/positive"}
          windows: {type: integer, minimum: 2}
          tolerance: {$ref: "#/definitions/positive"}
          max_time: {$ref: "#/definitions/positive"}
      sample:
        type: object
        additionalProperties: false
        required: [frames, frame_interval, snapshot_every, exit_region]
        properties:
          frames: {$ref: "#/definitions/posint"}
          frame_interval: {$ref: "#/definitions/posint"}
          snapshot_every: {type: integer, minimum: 0}
          exit_region:
            type: object
            additionalProperties: false
            required: [margin, half_height]
            properties:
              margin: {$ref: "#/definitions/nonneg"}
              half_height: {$ref: "#/definitions/positive"}
      output:
        type: object
        additionalProperties: false
        required: [progress_seconds]
        properties:
          progress_seconds: {$ref: "#/definitions/positive"}
  sampling:
    type: object
    additionalProperties: false
    required: [sets]
    properties:
      sets: {type: integer, minimum: 2, description: "sample sets per run, at least 2 for a standard error; a whole number per fill"}
      fills:
        type: integer
        minimum: 1
        default: 2
        description: >-
          independent fills per system (seeds grains.seed + f); each run's sets are split evenly over them,
          and its error bars are over the fills (docs/statistics.md, "Two levels: fills and sets")
  snapshot:
    type: object
    additionalProperties: false
    required: [frames, frame_interval, runs]
    properties:
      frames: {$ref: "#/definitions/posint"}
      frame_interval: {$ref: "#/definitions/posint"}
      contact_network:
        type: boolean
        default: false
        description: "optional; the VTU export's contact network too (contacts_<i>.vtu, lines with the normal force)"
      runs:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [system, h_o]
          properties:
            system: {$ref: "#/definitions/system_name"}
            h_o: {oneOf: [{$ref: "#/definitions/positive"}, {const: none}]}
  coarse_graining:
    type: object
    additionalProperties: false
    required: [kernel, width, spacing, x_range, gaussian_cutoff]
    properties:
      kernel: {enum: [heaviside, gaussian]}
      width: {$ref: "#/definitions/positive"}
      spacing: {$ref: "#/definitions/positive"}
      x_range: {$ref: "#/definitions/positive"}
      gaussian_cutoff: {$ref: "#/definitions/positive"}
  figures:
    type: object
    additionalProperties: false
    required: [dpi, fig1]
    properties:
      dpi: {$ref: "#/definitions/posint"}
      fig1:
        type: object
        additionalProperties: false
        required: [y_max]
        properties:
          y_max: {$ref: "#/definitions/positive"}
  claims:
    type: object
    additionalProperties: false
    required: [n_sigma, tolerance, smooth_deficit, smooth_deficit_tolerance, unchanged_above]
    properties:
      n_sigma: {$ref: "#/definitions/positive"}
      alpha:
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 0.5
        default: 0.05
        description: >
          optional; the family-wise error of the claims' verdicts: the chance that any of the report's tests
          says yes or no wrongly (Holm's step-down over all of them, Student-t intervals; docs/statistics.md,
          "How a claim is decided"). n_sigma no longer decides a claim: it is the steadiness and
          accuracy-cost studies' band.
      tolerance: {$ref: "#/definitions/positive"}
      calibration_trials:
        type: integer
        minimum: 100
        default: 4000
        description: >
          optional; synthetic trials per row of tables/calibration.csv (analysis/calibration.py). At 4000 a
          rate at level 0.01 has a Monte Carlo error of 0.0016, a third of the way to the 1.5 x nominal bound.
      smooth_deficit: {$ref: "#/definitions/nonneg"}
      smooth_deficit_tolerance: {$ref: "#/definitions/positive"}
      unchanged_above: {$ref: "#/definitions/nonneg"}
      power:
        type: number
        minimum: 0.5
        exclusiveMaximum: 1
        default: 0.8
        description: >
          optional; the power analysis (tables/power.csv, analysis/power.py): the probability with which a
          test is to resolve at the set length it reports. It changes no claim.
      extend:
        type: object
        additionalProperties: false
        default: {}
        description: >
          optional; the budgeted extension (workflow/rules/extend.smk, analysis/extension.py; docs/statistics.md,
          "A budgeted extension"): after the base design, up to `rounds` rounds each add `fills_per_round` fills
          to the runs whose tests are still open, while their price stays within `budget_cpu_hours`. With
          rounds >= 1 round r's family is decided at alpha / 2^(r+1) (the last at alpha / 2^R): the base
          design's claims then spend alpha / 2. Needs sampling.fills >= 2.
        properties:
          rounds: {type: integer, minimum: 0, default: 0, description: "extension rounds after the base design (0: none)"}
          fills_per_round: {type: integer, minimum: 1, default: 2, description: "fills a round adds to each run it extends"}
          budget_cpu_hours: {type: number, minimum: 0, default: 0,
                             description: "the CPU hours all rounds may be priced at (the base design's measured costs)"}
      roles:
        type: object
        additionalProperties: false
        default: {smooth: smooth, rough: rough}
        description: >
          optional; the systems that play the paper's smooth and rough front/rear walls in the claims
          that compare them (default: the systems of those names). A role whose system the config lacks
          (or null) leaves the claims that need it not resolved; a role given here must name a system.
        properties:
          smooth: {$ref: "#/definitions/role", default: smooth}
          rough: {$ref: "#/definitions/role", default: rough}
