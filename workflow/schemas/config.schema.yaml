$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  chuteflow workflow configuration (config.yaml). The schema checks structure, types and ranges;
  the selected preset is then validated again by chuteflow.config (geometry_from_dict,
  run_from_dict), which refuses unknown keys and out-of-range values naming the key.
type: object
additionalProperties: false
required: [preset, presets]
properties:
  preset:
    type: string
    description: name of the preset to run (a key of presets)
  results_dir:
    type: string
    minLength: 1
    default: results
    description: root of every output; results go to <results_dir>/<preset>/
  runs:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string, minLength: 1}
    description: >
      run ids of the preset to make (default: all); the tables, fits and figures then use these
      runs only, and the tables say so (e.g. --config 'runs=[theta20.0_bog0_e0.00]')
  from_published:
    type: [string, "null"]
    minLength: 1
    default: null
    description: >
      a published campaign folder (e.g. published/paper, written by `snakemake publish`): its
      per-run tables become the sources of the DAG, so the fits, tables, figures and report are
      rebuilt without any simulation, from the runs published there (the tables name the rest)
  publish_to:
    type: [string, "null"]
    minLength: 1
    default: null
    description: where `snakemake publish` writes the ended runs (default published/<preset>)
  presets:
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/preset"}
  health:
    type: object
    additionalProperties: false
    description: >-
      thresholds of a run's numerical health (chuteflow.config.HealthConfig), not part of any
      run's identity: a run beyond them is unfit (its scalar row says so, the fits leave it out
      and name it); the time-step limits are checked before any job
    properties:
      max_overlap_d: {$ref: "#/$defs/positive"}
      max_capped_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      max_residual: {$ref: "#/$defs/positive"}
      dt_warn_ratio: {$ref: "#/$defs/positive"}
      dt_refuse_ratio: {$ref: "#/$defs/positive"}
  figures:
    type: object
    additionalProperties: false
    description: style, widths, formats and resolution of every figure (chuteflow.figures.style.configure)
    properties:
      style: {type: [string, "null"], minLength: 1}
      rc: {type: object}
      single_column_in: {type: number, exclusiveMinimum: 0, maximum: 20}
      double_column_in: {type: number, exclusiveMinimum: 0, maximum: 20}
      formats:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [pdf, png, svg, eps]}
      dpi: {type: integer, minimum: 50, maximum: 2400}

$defs:
  positive: {type: number, exclusiveMinimum: 0}
  nonneg: {type: number, minimum: 0}

  geometry:
    type: object
    additionalProperties: false
    properties:
      n_free: {type: integer, minimum: 1, maximum: 10000000}
      length_d: {type: number, minimum: 4, maximum: 100000}
      d_mean: {$ref: "#/$defs/positive"}
      size_ratio: {type: number, minimum: 1}
      rho: {$ref: "#/$defs/positive"}
      g: {$ref: "#/$defs/positive"}
      seed: {type: integer, minimum: 0}
      deposit_gravity_factor: {type: number, exclusiveMinimum: 0, maximum: 1}
      deposit_dt: {$ref: "#/$defs/positive"}
      deposit_max_steps: {type: integer, minimum: 1}
      deposit_solver_tol: {$ref: "#/$defs/positive"}
      bottom: {enum: [polydisperse, monodisperse]}
      deposit_rest_velocity_star: {$ref: "#/$defs/positive"}
      lattice_spacing_factor: {type: number, minimum: 1}

  run:
    allOf:
      - {$ref: "#/$defs/run_fields"}
      - required: [dt, n_steps, record_every, checkpoint_every]

  boundary_settings:
    description: >-
      settings of one boundary's searches that differ from the phase_boundaries section's: its
      own angle range, tolerance, or run keys (over the section's run). A boundary with its own
      run keys makes its own runs (results/<preset>/boundaries/runs_<boundary>/...); without,
      the two searches share the runs they both make. theta_acc needs runs long enough that a
      developing flow is not called accelerating (docs/phase-boundaries.md)
    type: object
    additionalProperties: false
    properties:
      theta_range:
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
      tolerance_deg: {type: number, minimum: 0.01}
      run: {$ref: "#/$defs/run_fields"}

  run_fields:
    type: object
    additionalProperties: false
    properties:
      dt: {$ref: "#/$defs/positive"}
      n_steps: {type: integer, minimum: 1, maximum: 100000000}
      record_every: {type: integer, minimum: 1}
      checkpoint_every: {type: integer, minimum: 1}
      contact:
        type: object
        additionalProperties: false
        description: theta, bog, e_n, e_t are set per run by the campaign
        properties:
          mu: {$ref: "#/$defs/nonneg"}
          k_r: {$ref: "#/$defs/nonneg"}
          rupture_length_basis: {enum: [diameter, radius]}
          friction_threshold: {enum: [normal, shifted]}
          adhesion_onset: {enum: [contact, wet_thickness]}
      solver:
        type: object
        additionalProperties: false
        properties:
          theta_mj: {type: number, minimum: 0.5, maximum: 1}
          tol: {$ref: "#/$defs/positive"}
          max_iterations: {type: integer, minimum: 1}
          min_iterations: {type: integer, minimum: 1}
          overlap_tol_d: {$ref: "#/$defs/positive"}
          relaxation: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 2}
          alert_d: {$ref: "#/$defs/positive"}
          verlet_skin_d: {$ref: "#/$defs/positive"}
          threads: {type: integer, minimum: 1}
          strips: {type: integer, minimum: 1, maximum: 64}
          method: {enum: [nlgs, nncg, nesterov]}
          open_contact_bound: {enum: [end_of_step, next_prediction]}
          sweep_order: {enum: [top_down, bottom_up, key]}
      regime:
        type: object
        additionalProperties: false
        properties:
          window_star: {$ref: "#/$defs/positive"}
          no_flow_velocity_star: {$ref: "#/$defs/positive"}
          steady_rel_change: {$ref: "#/$defs/positive"}
          min_time_star: {$ref: "#/$defs/positive"}
          accelerating_velocity_star: {$ref: "#/$defs/positive"}
          early_stop: {type: boolean}
          target_rel_error: {type: number, minimum: 0}

  block:
    type: object
    additionalProperties: false
    required: [geometry, theta_deg, bog]
    properties:
      geometry: {type: string, pattern: "^[A-Za-z0-9]+$"}
      theta_deg:
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
      bog:
        type: array
        minItems: 1
        items: {type: number, minimum: 0}
      e:
        type: array
        minItems: 1
        default: [0.0]
        items: {type: number, minimum: 0, maximum: 1}
      study:
        description: >-
          campaign (the θ × Bo_g study: phase diagram, fits, Figs. 3-18) or restitution (the
          appendix, Fig. 19); default campaign. A campaign may mix geometries (layer heights).
        enum: [campaign, restitution]
        default: campaign
      run:
        description: >-
          keys of the preset's run section that differ for this block's runs (merged into it,
          section by section), e.g. {n_steps: 27000} for a thicker layer
        $ref: "#/$defs/run_fields"
      window_star:
        description: >-
          [start, end] of the analysed window in sqrt(H/g) for this block's runs, instead of
          [steady_window_start_star, end of run] (the paper's Fig. 19 uses [100, 120]). A
          window with an end is the last moments of the flow: the runs end there (at the first
          frame with t >= end; their regime.end_star), unless n_steps or an early stop comes
          first
        type: array
        minItems: 2
        maxItems: 2
        items: {type: [number, "null"], minimum: 0}
      start_from:
        description: >-
          run id of a run of the same preset and geometry that starts from rest; this block's
          runs start from its last frame (a flowing state) instead of from the packing at rest,
          and their run ids end in _fromflow. A flow that a layer cannot start from rest may
          persist once it flows (the quick preset's high-Bo_g runs).
        type: string
        pattern: "^theta[0-9.]+_bog[0-9.]+_e[0-9.]+(_[A-Za-z0-9]+)?$"

  phase_boundaries:
    description: >-
      `snakemake phase_boundaries`: theta_start(Bo_g) and theta_acc(Bo_g) by bisection on one
      geometry, one search per Bo_g and packing seed (workflow/rules/boundaries.smk,
      docs/phase-boundaries.md)
    type: object
    additionalProperties: false
    required: [bog, theta_range, seeds]
    properties:
      geometry:
        description: the preset's geometry searched on (its packing seed replaced by each of seeds)
        type: string
        pattern: "^[A-Za-z0-9]+$"
        default: main
      bog:
        description: the Bo_g values, one pair of searches each
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 0}
      theta_range:
        description: "[min, max] of the bisection in degrees, 0 < min < max < 90, multiples of 0.001"
        type: array
        minItems: 2
        maxItems: 2
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}
      tolerance_deg:
        description: a search ends once its bracket is at most this wide (degrees)
        type: number
        minimum: 0.01
        default: 0.25
      seeds:
        description: packing seeds, one realisation each (at least two, for the spread)
        type: array
        minItems: 2
        uniqueItems: true
        items: {type: integer, minimum: 0}
      boundaries:
        description: >-
          which boundaries to search (default both); theta_start alone lets a run stop as soon
          as it clearly flows (regime.accelerating_velocity_star in run), which the steady /
          accelerating distinction of theta_acc forbids
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [theta_start, theta_acc]}
        default: [theta_start, theta_acc]
      e:
        description: restitution e_n = e_t of the searches' runs
        type: number
        minimum: 0
        maximum: 1
        default: 0.0
      run:
        description: >-
          keys of the preset's run section that differ for the searches' runs (merged into it),
          e.g. {n_steps: 54000, regime: {min_time_star: 20}} for the run length
        $ref: "#/$defs/run_fields"
      theta_start: {$ref: "#/$defs/boundary_settings"}
      theta_acc: {$ref: "#/$defs/boundary_settings"}
      mu_s:
        description: >-
          mu_s of the continuum model's onset: onset (tan theta_start at Bo_g = 0 of the same
          packing seed; Bo_g = 0 must be in bog) or a number
        oneOf:
          - {const: onset}
          - {type: number, exclusiveMinimum: 0}
        default: onset
      check:
        description: >-
          `snakemake phase_boundaries_check`: the two runs that end each converged bracket,
          rerun length_factor times longer at these Bo_g and seeds (defaults: every Bo_g, the
          first seed), must keep their class
        type: object
        additionalProperties: false
        properties:
          bog:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, minimum: 0}
          seeds:
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: integer, minimum: 0}
          length_factor: {type: number, exclusiveMinimum: 1, default: 2.0}

  preset:
    type: object
    additionalProperties: false
    required: [geometries, run, campaign, steady_window_start_star, analysis, fits, resources]
    properties:
      description: {type: string}
      geometries:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z0-9]+$"}
        additionalProperties: {$ref: "#/$defs/geometry"}
      run: {$ref: "#/$defs/run"}
      campaign:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/block"}
      steady_window_start_star: {$ref: "#/$defs/nonneg"}
      analysis:
        type: object
        additionalProperties: false
        properties:
          regimes:
            type: array
            items: {enum: [no_flow, steady, accelerating, undetermined]}
          cutoffs:
            type: array
            minItems: 1
            items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
          min_frames: {type: integer, minimum: 2}
          min_blocks: {type: integer, minimum: 1}
          n_boot: {type: integer, minimum: 2}
          seed: {type: integer, minimum: 0}
          block_factor: {$ref: "#/$defs/positive"}
          coordination:
            description: >-
              Z and Z_c (chuteflow.analysis.contacts): glued, how a contact with the glued
              bottom counts (per_grain: once, the default; full: twice; exclude); adhesive,
              which contacts Z_c counts (tensile: pulling, fn < 0, the default; bonded)
            type: object
            additionalProperties: false
            properties:
              glued: {enum: [per_grain, full, exclude]}
              adhesive: {enum: [tensile, bonded]}
          plug:
            description: >-
              Y_c and H_c (chuteflow.analysis.plug): difference_at, where a layer difference
              dV/V is placed (boundary of the two layers, the default, or lower_centre); height,
              the H of H_c = H - Y_c (flow: the phi profile's flow height, the default; packing)
            type: object
            additionalProperties: false
            properties:
              difference_at: {enum: [boundary, lower_centre]}
              height: {enum: [flow, packing]}
      fits:
        type: object
        additionalProperties: false
        properties:
          gdot_max: {$ref: "#/$defs/positive"}
          rumpf_fit:
            description: >-
              the Rumpf-Richefeu k (eq. 19): mean (the mean over the cohesive runs of
              mu_s phi Z / pi, the default) or origin (tau_c* = k Bo_g through the origin, as
              the other tau_c routes)
            enum: [mean, origin]
          I_targets:
            type: array
            items: {$ref: "#/$defs/positive"}
          phi: {type: [number, "null"], exclusiveMinimum: 0, exclusiveMaximum: 1}
          mu_s: {type: [number, "null"], exclusiveMinimum: 0}
          paper_scale_from:
            description: >-
              a published campaign at the paper's scale (e.g. published/paper): the comparison
              table shows chuteflow's value there beside this preset's (from its
              tables/paper_comparison.csv once published; until then "not yet published")
            type: [string, "null"]
            minLength: 1
          expected:
            description: >-
              quantity of the comparison table -> one clause saying whether this preset's layer
              is expected to give the paper's value, and why (column expected_here)
            type: object
            additionalProperties: {type: string, minLength: 1}
      phase_boundaries: {$ref: "#/$defs/phase_boundaries"}
      resources:
        type: object
        additionalProperties: false
        required: [runtime, mem_mb]
        properties:
          runtime: {type: integer, minimum: 1, description: minutes per simulation}
          mem_mb: {type: integer, minimum: 1}
