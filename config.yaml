# chuteflow workflow configuration (validated against workflow/schemas/config.schema.yaml).
#
#   snakemake --cores 2                          # the default preset (quick)
#   snakemake --cores 2 --config preset=paper    # the paper's campaign (75 simulations)
#   snakemake --cores 2 --config preset=smoke results_dir=/tmp/cf   # seconds; the test's DAG
#   snakemake --cores 2 --config preset=deep_steady 'runs=[theta20.0_bog0_e0.00,theta22.0_bog0_e0.00]'
#                          # some runs of a preset only: its tables, fits and figures from them
#
# Outputs: <results_dir>/<preset>/{packings,runs,fits,tables,figures}.
#
# Every preset holds
#   geometries      name -> chuteflow GeometryConfig keys (one packing per geometry)
#   run             chuteflow RunConfig keys shared by all runs of the preset (dt, n_steps,
#                   record_every, checkpoint_every, contact / solver / regime sections);
#                   theta_deg, contact.bog, contact.e_n and contact.e_t come from the campaign
#   campaign        list of blocks; each block is the Cartesian product theta_deg x bog x e on one
#                   geometry (e sets e_n = e_t). Run id: theta<θ:.1f>_bog<Bo_g:g>_e<e:.2f>, with
#                   _<geometry> appended when the geometry is not `main`, and _fromflow when the
#                   block starts from another run's last frame (start_from: <run id>)
#   steady_window_start_star   start of the analysed steady window, in sqrt(H/g) (H of the packing)
#   analysis        chuteflow.analysis.RunAnalysis settings, and which regimes are analysed
#   fits            settings of the global fits (chuteflow.fits)
#   resources       per-simulation cluster resources (runtime in minutes, mem_mb)

preset: quick
results_dir: results

# Numerical health of every run (chuteflow.config.HealthConfig; docs/guarantees.md), measured by
# the analysis from each run file's per-step diagnostics. Not part of any run's identity:
# changing it reruns the per-run tables, never a simulation. A run beyond a threshold is unfit:
# its scalar row says so (columns fit, health_note), the fits leave it out and the comparison
# table and the figures name it. From the stress benchmark (README, "Stress"): the largest
# overlap it measured is 5.3e-2 d (dt x 5 on a 64 d layer), the largest fraction of steps at the
# sweep cap 40 % (the same scene); the largest residual of a time-step scan 2.1e-3. The time
# step is checked before any job: sqrt(g H) dt / d above dt_warn_ratio is warned of, above
# dt_refuse_ratio refused (the paper 0.071, quick 0.035; measured limits in docs/guarantees.md).
health:
  max_overlap_d: 0.1
  max_capped_fraction: 0.5
  max_residual: 0.25
  dt_warn_ratio: 0.18
  dt_refuse_ratio: 0.5

# Figures of every preset (chuteflow.figures.style.configure). Changing this section reruns the
# figure rules only. style: a Matplotlib style file (a path relative to this file) or a built-in
# style name, applied over chuteflow's look; rc: rcParams over that (e.g. {font.size: 8});
# single/double_column_in: the widths figures are drawn at (in); formats: any of pdf, png, svg,
# eps; dpi: of the raster formats. Beside each figure: figNN_<name>.data.csv, the numbers it shows.
figures:
  style: null
  rc: {}
  single_column_in: 3.4
  double_column_in: 7.0
  formats: [pdf, png]
  dpi: 200

presets:
  # ------------------------------------------------------------------------------------------
  # smoke: the whole DAG in seconds. 60 grains, 2000 steps; the regime rule is loosened so that
  # the short flowing runs count as steady and the analysis path is exercised; one run starts
  # from another's last frame (start_from). Not physics.
  smoke:
    description: "60 grains, 2000 steps, 5 runs: exercises every rule in seconds (not physics)"
    geometries:
      main: {n_free: 60, length_d: 8.0, seed: 7, deposit_max_steps: 4000}
      restitution: {n_free: 50, length_d: 8.0, seed: 8, deposit_max_steps: 4000}
    run:
      dt: 2.0e-4
      n_steps: 2000
      record_every: 20
      checkpoint_every: 1000
      contact: {mu: 0.2, k_r: 5.0e-4}
      solver: {threads: 1}
      regime: {window_star: 2.0, min_time_star: 4.0, steady_rel_change: 0.5}
    campaign:
      - {geometry: main, theta_deg: [24.0, 28.0], bog: [0], e: [0.0]}
      - {geometry: main, theta_deg: [22.0], bog: [5], e: [0.0]}
      - {geometry: main, theta_deg: [26.0], bog: [10], e: [0.0], start_from: theta28.0_bog0_e0.00}
      # a window with an end: the run ends there (regime.end_star), as the appendix's runs do
      - {geometry: restitution, study: restitution, theta_deg: [24.5], bog: [30], e: [0.2],
         window_star: [1.0, 3.0]}
    steady_window_start_star: 2.0
    analysis:
      regimes: [steady]
      cutoffs: [0.01, 0.007, 0.005]
      min_frames: 10
      min_blocks: 3
      n_boot: 50
      seed: 12345
      block_factor: 1.0
    fits: {gdot_max: 1.6, I_targets: [0.05, 0.1, 0.15], phi: null, mu_s: null}
    # `snakemake phase_boundaries`: the mechanics of the searches in seconds (a 6-degree
    # bracket: the two ends and two midpoints per search; a steady flow may change by 25 % per
    # window, as the 60-grain flows still develop at 2000 steps), not physics
    phase_boundaries:
      bog: [0, 1]
      theta_range: [12.0, 36.0]
      tolerance_deg: 6.0
      seeds: [7, 9]
      run:
        regime: {steady_rel_change: 0.25}
      check: {bog: [0], length_factor: 2.0}
    resources: {runtime: 5, mem_mb: 1000}

  # ------------------------------------------------------------------------------------------
  # quick (default): the paper's physics on a 4x smaller layer, in <= 15 minutes on 2 cores.
  # 330 grains, L = 20 d, H = 16 d (the paper: 5280, 80 d, 64 d); 18000 steps of 2e-4 s
  # (~40 sqrt(H/g); the paper ~555), steady window from 18 sqrt(H/g) (a 330-grain flow at
  # theta = 22, Bo_g = 0 levels off after ~30 sqrt(H/g), measured). Bootstrap blocks of
  # 2 (not 5) integrated correlation times, so that the short window holds >= 3 blocks.
  # From rest: a layer 4x thinner than the paper's yields under a 4x smaller cohesion (at the
  # bottom, tan(theta) - mu_s must exceed tau_c / (phi rho g H cos theta)). Measured on this
  # layer, starting from rest: Bo_g = 2.5 does not flow at theta = 20, Bo_g = 5 not at <= 22,
  # Bo_g = 7.5 not at <= 24, Bo_g = 10 not at 26, Bo_g = 15 not even at 30. So the main grid is
  # theta {20, 22, 24, 26} x Bo_g {0, 2.5, 5, 7.5} (16 runs, 10 of them flow).
  # From a flowing state: the same layer keeps flowing at Bo_g = 15-30 once it flows (in a
  # flow only ~1.2 of the ~3 contacts per grain are adhesive, at rest all are). The surface
  # aggregates that make sigma grow with Bo_g, and the plug, need that range: sigma and H_c
  # do not grow up to Bo_g = 10 on 16, 24 or 32 d layers (docs/results.md). So a block starts from
  # the last frame of the (26, 7.5) run (start_from): Bo_g = 20 at theta {26, 28, 30} (three
  # angles at one Bo_g, as the local Coulomb fits of Fig. 17 need) and Bo_g = 30 at theta = 30.
  # Measured on this machine (one core each): 74-141 s per run; all four steady, with a plug
  # (H_c = 4.4-6.2 d at cutoff 0.01) and sigma = 0.70-0.82 d against 0.55-0.68 d at Bo_g <= 7.5.
  # The restitution study (paper: H ~ 54 d, Bo_g = 30, theta = 24.5) is scaled like the main
  # grid (H ~ 13.7 d, Bo_g = 2.5, e in {0, 0.5}).
  quick:
    description: "330 grains (H ~ 16 d): 16 runs from rest + 4 from a flowing state; 2 restitution runs"
    geometries:
      main: {n_free: 330, length_d: 20.0, seed: 1}
      restitution: {n_free: 280, length_d: 20.0, seed: 2}
    run:
      dt: 2.0e-4
      n_steps: 18000
      record_every: 100
      checkpoint_every: 4500
      contact: {mu: 0.2, k_r: 5.0e-4}
      solver: {threads: 1}
      regime: {window_star: 8.0, min_time_star: 30.0, steady_rel_change: 0.1}
    campaign:
      - {geometry: main, theta_deg: [20.0, 22.0, 24.0, 26.0], bog: [0, 2.5, 5, 7.5], e: [0.0]}
      - {geometry: main, theta_deg: [26.0, 28.0, 30.0], bog: [20], e: [0.0],
         start_from: theta26.0_bog7.5_e0.00}
      - {geometry: main, theta_deg: [30.0], bog: [30], e: [0.0],
         start_from: theta26.0_bog7.5_e0.00}
      - {geometry: restitution, study: restitution, theta_deg: [24.5], bog: [2.5], e: [0.0, 0.5]}
    steady_window_start_star: 18.0
    analysis:
      regimes: [steady]
      cutoffs: [0.01, 0.007, 0.005]
      min_frames: 20
      min_blocks: 3
      n_boot: 200
      seed: 12345
      block_factor: 2.0
    fits:
      gdot_max: 1.6
      I_targets: [0.05, 0.1, 0.15]
      phi: null
      mu_s: null
      # beside each number: chuteflow's at the paper's scale, once that campaign is published,
      # and what the 16 d layer is expected to give (docs/results.md, the sections named)
      paper_scale_from: published/paper
      expected:
        mu0: "not expected to differ: 0.254 +- 0.006 at 65 d (18-22 deg); on 16 d realisations scatter by ~0.02, more than their errors (mu(I))"
        dmu_over_I0: "not expected to differ: 1.01 +- 0.06 at 65 d (18-22 deg); the 16 d realisations scatter beyond their errors (mu(I))"
        k_umax: "expected to differ at every depth: tau_c from u_max falls with theta at fixed Bo_g, so no constant k (0.044 at 65 d; The plug and tau_c)"
        k_Hc_0.01: "expected lower on 16 d: the cutoff rule's plug grows with depth (dV/V ~ d/H): 0.065 on 16 d, 0.151 on 32 d, 0.210 at 65 d (The plug and tau_c)"
        k_Hc_0.007: "expected lower on 16 d: the plug grows with depth: 0.055 on 16 d, 0.113 on 32 d, 0.168 at 65 d (The plug and tau_c)"
        k_Hc_0.005: "expected lower on 16 d: the plug grows with depth: 0.041 on 16 d, 0.139 at 65 d (The plug and tau_c)"
        k_rumpf_Z: "expected lower by definition: this table averages each run's phi_bulk; the paper's constants and a fit through the origin give 0.205 +- 0.003 on 16 d (Rumpf's tau_c)"
        k_rumpf_Zc: "expected near: the paper's definitions overshoot 0.067 by 19 % on 16 d; 0.052 at 65 d (Rumpf's tau_c)"
        lambda_slip: "expected ~1 d at every depth (16-65 d) on the polydisperse bottom; the paper's 2 d needs its monodisperse bottom (Slip at the bottom)"
    # `snakemake phase_boundaries` (docs/phase-boundaries.md): theta_start and theta_acc on the
    # main layer (H ~ 16 d) at the main grid's Bo_g, two packings (seed 1 is the campaign's).
    # theta_start: the campaign's run settings and regime rule (its early stop ends a pile at
    # rest at 30 sqrt(H/g)); [15, 35] halved 7 times: brackets of 0.156 degree, 9 runs per Bo_g
    # and seed. theta_acc: its own runs, to 159 sqrt(H/g) with no early stop before 80: a flow
    # from rest on this layer takes 60-160 sqrt(H/g) to level off, and at 30 sqrt(H/g) the early
    # stop called the developing flows at 32 and 35 degrees accelerating (at 41 and 44). 35
    # degrees is the top: at 40 the largest overlap reaches 0.12 d at this time step (> 0.1).
    phase_boundaries:
      bog: [0, 2.5, 5, 7.5]
      theta_range: [15.0, 35.0]
      tolerance_deg: 0.25
      seeds: [1, 2]
      theta_acc:
        run: {n_steps: 72000, regime: {min_time_star: 80.0}}
      check: {bog: [0, 7.5], seeds: [1], length_factor: 2.0}
    resources: {runtime: 30, mem_mb: 2000}

  # ------------------------------------------------------------------------------------------
  # depth: the evidence that the plug the cutoff rule measures depends on the layer depth at fixed
  # (theta, Bo_g) (docs/results.md, "The plug and tau_c"). From rest at 26: Bo_g = 7.5 on the 16 d
  # and 24 d layers, Bo_g = 10 on the 24 d and 32 d layers (the quick preset's settings; thicker
  # layers run longer, in sqrt(H/g) as in time to level off), plus Bo_g = 0 on 16 d. Read H_c
  # in tables/runs.csv and Fig. 4; the fits need more runs than this (mu(I) needs three Bo_g = 0
  # runs) and say "not fitted" (cost: docs/results.md, "Cost of the presets").
  depth:
    description: "the plug against the layer depth at theta = 26: 16, 24 and 32 d layers, from rest"
    geometries:
      main: {n_free: 330, length_d: 20.0, seed: 1}
      thick: {n_free: 495, length_d: 20.0, seed: 3}
      deep: {n_free: 660, length_d: 20.0, seed: 4}
    run:
      dt: 2.0e-4
      n_steps: 18000
      record_every: 100
      checkpoint_every: 4500
      contact: {mu: 0.2, k_r: 5.0e-4}
      solver: {threads: 1}
      regime: {window_star: 8.0, min_time_star: 30.0, steady_rel_change: 0.1}
    campaign:
      - {geometry: main, theta_deg: [26.0], bog: [0, 7.5], e: [0.0]}
      - {geometry: thick, theta_deg: [26.0], bog: [7.5, 10], e: [0.0], run: {n_steps: 28000},
         window_star: [26.0, null]}
      - {geometry: deep, theta_deg: [26.0], bog: [10], e: [0.0], run: {n_steps: 27000},
         window_star: [22.0, null]}
    steady_window_start_star: 18.0
    analysis:
      regimes: [steady]
      cutoffs: [0.01, 0.007, 0.005]
      min_frames: 20
      min_blocks: 3
      n_boot: 200
      seed: 12345
      block_factor: 2.0
    fits: {gdot_max: 1.6, I_targets: [0.05, 0.1, 0.15], phi: null, mu_s: null}
    resources: {runtime: 60, mem_mb: 3000}

  # ------------------------------------------------------------------------------------------
  # deep: the paper's depth (H ~ 64 d) on a 4x narrower box (L = 20 d, 1320 grains; K(r) needs
  # r up to 10 d), from rest as the paper does, over 90000 steps of 2e-4 s =
  # 100 sqrt(H/g) (one sqrt(H/g) is 900 steps at this depth), a frame every 450 steps
  # (0.5 sqrt(H/g), as the paper's 500). The grid fits a budget of 2 h on 2 cores:
  # Bo_g = 0 at 18, 20, 22 (mu(I), Figs. 9-10), the point of Fig. 3b (20, 20), and one cohesive
  # flow, (26, 30). What it measures (docs/results.md, "Phase diagram"): which points flow
  # from rest -- (20, 20) does not -- and how the flows develop. They are not steady within
  # 100 sqrt(H/g): V approaches its plateau with a time constant of 24-44 sqrt(H/g) (measured),
  # so (18, 0) and (20, 0) are stopped as accelerating at 68-71 sqrt(H/g) and (22, 0), (26, 30)
  # end at 0.90-0.95 of their plateau (cost: docs/results.md, "Cost of the presets").
  # Steady values at this depth need deep_steady.
  deep:
    description: "the paper's depth from rest: 1320 grains (L = 20 d, H ~ 64 d), 5 runs of 100 sqrt(H/g)"
    geometries:
      main: {n_free: 1320, length_d: 20.0, seed: 1}
    run:
      dt: 2.0e-4
      n_steps: 90000
      record_every: 450
      checkpoint_every: 9000
      contact: {mu: 0.2, k_r: 5.0e-4}
      solver: {threads: 1}
      regime: {window_star: 10.0, min_time_star: 60.0, steady_rel_change: 0.05}
    campaign:
      - {geometry: main, theta_deg: [18.0, 20.0, 22.0], bog: [0], e: [0.0]}
      - {geometry: main, theta_deg: [20.0], bog: [20], e: [0.0]}
      - {geometry: main, theta_deg: [26.0], bog: [30], e: [0.0]}
    steady_window_start_star: 60.0
    analysis:
      regimes: [steady]
      cutoffs: [0.01, 0.007, 0.005]
      min_frames: 20
      min_blocks: 3
      n_boot: 200
      seed: 12345
      block_factor: 2.0
    fits: {gdot_max: 1.6, I_targets: [0.05, 0.1, 0.15], phi: null, mu_s: null}
    # `snakemake phase_boundaries --config preset=deep`: theta_start on the 20 d box at the
    # paper's depth, from rest, the workflow's form of benchmarks/onset_probe.py: a run stops as
    # soon as it clearly flows (V > 0.5 sqrt(gd) over a window of 10 sqrt(H/g), still rising)
    # or clearly does not (V < 0.01 over two windows), from 20 sqrt(H/g) on. theta_acc needs
    # runs of the paper's length at this depth (flows approach their plateau with a time
    # constant of 24-44 sqrt(H/g)); docs/phase-boundaries.md gives both costs
    phase_boundaries:
      boundaries: [theta_start]
      bog: [0, 10, 20, 30]
      theta_range: [14.0, 32.0]
      tolerance_deg: 0.25
      seeds: [1, 2]
      run:
        n_steps: 36000
        regime: {window_star: 10.0, min_time_star: 20.0, accelerating_velocity_star: 0.5}
      check: {bog: [20], seeds: [1], length_factor: 2.0}
    resources: {runtime: 240, mem_mb: 4000}

  # ------------------------------------------------------------------------------------------
  # deep_steady: the paper's protocol (5e5 steps, ~555 sqrt(H/g); the regime rule and the steady
  # window of `paper`) on the deep preset's box, for steady values at the paper's depth. The
  # grid keeps the points that flow from rest at this depth (benchmarks/onset_probe.py,
  # docs/results.md): Bo_g = 0 at 16-22; Bo_g = 10 at 20-24; Bo_g = 20 at 24-28; Bo_g = 30 at
  # 26-30 (at 24 it does not flow); (20, 20) for Fig. 3b; the appendix on H ~ 54 d (1114 grains).
  # With the precision stop a flowing run ends from ~295 sqrt(H/g) on, or at n_steps when V
  # wanders slowly (cost: docs/results.md, "Cost of the presets"; the runtime model charges
  # every run to n_steps). The restitution runs end at 120 sqrt(H/g). Every run resumes from
  # its checkpoints; --config 'runs=[...]' makes a part of the grid.
  deep_steady:
    description: "the paper's protocol at the paper's depth on L = 20 d: 14 + 4 runs of 5e5 steps"
    geometries:
      main: {n_free: 1320, length_d: 20.0, seed: 1}
      restitution: {n_free: 1114, length_d: 20.0, seed: 2}
    run:
      dt: 2.0e-4
      n_steps: 500000
      record_every: 450
      checkpoint_every: 18000
      contact: {mu: 0.2, k_r: 5.0e-4}
      # the default solver, as in the paper preset (docs/speed.md, "Accuracy at the paper's
      # depth", measured on this preset's runs)
      solver: {threads: 1}
      # precision stop: a steady run ends once V and the contact count over
      # the steady window (from 255 sqrt(H/g)) are known to 2 %, without drift, so >= 295
      regime: {window_star: 20.0, min_time_star: 200.0, target_rel_error: 0.02}
    campaign:
      - {geometry: main, theta_deg: [16.0, 18.0, 20.0, 22.0], bog: [0], e: [0.0]}
      - {geometry: main, theta_deg: [20.0, 22.0, 24.0], bog: [10], e: [0.0]}
      - {geometry: main, theta_deg: [20.0, 24.0, 26.0, 28.0], bog: [20], e: [0.0]}
      - {geometry: main, theta_deg: [26.0, 28.0, 30.0], bog: [30], e: [0.0]}
      # the appendix: "the last moments of the flow", t/sqrt(H/g) in [100, 120], so the runs
      # end at 120 (the window's end sets regime.end_star): ~1e5 steps, not 5e5
      - {geometry: restitution, study: restitution, theta_deg: [24.5], bog: [30],
         e: [0.0, 0.2, 0.5, 0.8], window_star: [100.0, 120.0]}
    steady_window_start_star: 255.0
    analysis:
      regimes: [steady]
      cutoffs: [0.01, 0.007, 0.005]
      min_frames: 20
      min_blocks: 3
      n_boot: 400
      seed: 12345
      # bootstrap blocks of 2 (not 5) integrated autocorrelation times: the precision stop ends a
      # run once V has >= 20 tau_int of its own in the window, but the slowest series the
      # analysis bootstraps (a layer's velocity, H(t), Z, the roughness) has a tau_int up to ~2x
      # that of V, so 5-tau_int blocks would leave fewer than min_blocks = 3 (measured: the paper
      # run at (26, 30) stopped at 318.7 sqrt(H/g) with 115 frames and tau_int = 9.3 frames)
      block_factor: 2.0
    fits: {gdot_max: 1.6, I_targets: [0.05, 0.1, 0.15], phi: null, mu_s: null}
    resources: {runtime: 2880, mem_mb: 8000}

  # ------------------------------------------------------------------------------------------
  # deep_bottom: the bottom the paper leaves open, at its depth. The paper's
  # bottom is "made rough with grains with the same diameter d"; chuteflow's default draws the
  # glued grains like the free ones. The deep_steady box, packing seed and run settings as its
  # runs were made (3.06e5 steps, ~340 sqrt(H/g), the window from 255 sqrt(H/g), blocks of
  # 2 tau_int), on glued grains of diameter d: compare u_slip, gdot_b and lambda_slip with
  # deep_steady's runs at the same (theta, Bo_g) (docs/results.md, "Slip at the bottom").
  # Too few runs for mu(I) or the tau_c fits, which say "not fitted".
  deep_bottom:
    description: "deep_steady's box and runs on a bottom of glued grains of diameter d: 2 runs"
    geometries:
      main: {n_free: 1320, length_d: 20.0, seed: 1, bottom: monodisperse}
    run:
      dt: 2.0e-4
      n_steps: 306000
      record_every: 450
      checkpoint_every: 18000
      contact: {mu: 0.2, k_r: 5.0e-4}
      solver: {threads: 1}
      regime: {window_star: 20.0, min_time_star: 200.0, target_rel_error: 0.02}
    campaign:
      - {geometry: main, theta_deg: [22.0], bog: [0], e: [0.0]}
      - {geometry: main, theta_deg: [26.0], bog: [30], e: [0.0]}
    steady_window_start_star: 255.0
    analysis:
      regimes: [steady]
      cutoffs: [0.01, 0.007, 0.005]
      min_frames: 20
      min_blocks: 3
      n_boot: 400
      seed: 12345
      block_factor: 2.0
    fits: {gdot_max: 1.6, I_targets: [0.05, 0.1, 0.15], phi: null, mu_s: null}
    resources: {runtime: 2880, mem_mb: 8000}

  # ------------------------------------------------------------------------------------------
  # paper: Ma et al. (2026), Sec. II. 5280 grains, L ~ 80 d, H ~ 64 d; 5e5 steps of 2e-4 s
  # (~555 sqrt(H/g)), a frame every 500 steps; steady window = the last ~300 sqrt(H/g).
  #
  # The paper does not publish its 69-run grid. Chosen here: Bo_g in {0, 5, 15, 20, 25, 30, 35,
  # 45, 50} (the values in the paper's figures) x theta in 2-degree steps over [12, 28], minus the
  # points that cannot flow: theta = 12 (tan 12 = 0.21 < mu0 ~ 0.25, no flow even without
  # cohesion) is kept only at Bo_g = 0, and theta = 14 (tan 14 ~ mu0, the onset) only for
  # Bo_g <= 25. 9 + 4 x 8 + 4 x 7 = 69 runs. Every (Bo_g, theta) the figures name is in it:
  # (0,16) (15,20) (30,24) (50,26) of Figs. 5-6, theta = 20 at Bo_g = 0 and 20 (Fig. 3b),
  # Bo_g = 0 at 16-22 (Fig. 9), Bo_g = 5, 15, 25, 35, 45 (Fig. 14), Bo_g = 25 (Fig. 17).
  # Appendix: six restitution runs on a thinner layer (H ~ 54 d: 5280 x 54/64 = 4455 grains on the
  # same L), Bo_g = 30, theta = 24.5, e = e_n = e_t in {0, 0.05, 0.1, 0.2, 0.5, 0.8}.
  paper:
    description: "the paper's campaign: 5280 grains, 5e5 steps, 69 + 6 runs"
    geometries:
      main: {n_free: 5280, length_d: 80.0, seed: 1}
      restitution: {n_free: 4455, length_d: 80.0, seed: 2}
    run:
      dt: 2.0e-4
      n_steps: 500000
      record_every: 500
      checkpoint_every: 50000
      contact: {mu: 0.2, k_r: 5.0e-4}
      # two strips swept by two threads, for a cluster node of its own (docs/speed.md, "Two
      # threads"). On a 2-core machine run it with --set-threads simulate=1 (two one-thread runs
      # at once; the thread count is not part of a run's identity). The solver options measured
      # and set aside: docs/speed.md, "What was tried and set aside".
      solver: {threads: 2, strips: 2}
      # the precision stop as in deep_steady: a steady run ends once V and the contact count over
      # the steady window are known to 2 % (no drift), from ~295 sqrt(H/g) on
      regime: {window_star: 20.0, min_time_star: 200.0, target_rel_error: 0.02}
    # Every run at the default solver (nncg, tol 1.666e-4). Against the tightest solve at the
    # paper's depth it is within 1 sigma or 1 % on every quantity at this preset's (24, 30), at
    # its (20, 0) but for a noise-level H_c(0.005), and at (22, 0) and (24, 20) on the 20 d box;
    # at (26, 30) on the 20 d box it leaves H_c at the finest cutoff (0.005) a few per cent thin,
    # the one quantity it misses. The plug polish, measured as the remedy, did not resolvably
    # change it; nesterov misses Z_c there instead, and taking it would remake every run. The
    # numbers: docs/speed.md, "Accuracy at the paper's depth".
    campaign:
      - {geometry: main, bog: [0], e: [0.0],
         theta_deg: [12.0, 14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0]}
      - {geometry: main, bog: [5, 15, 20, 25], e: [0.0],
         theta_deg: [14.0, 16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0]}
      - {geometry: main, bog: [30, 35, 45, 50], e: [0.0],
         theta_deg: [16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0]}
      # the appendix's runs end at 120 sqrt(H/g), the end of its window (regime.end_star)
      - {geometry: restitution, study: restitution, theta_deg: [24.5], bog: [30],
         e: [0.0, 0.05, 0.1, 0.2, 0.5, 0.8], window_star: [100.0, 120.0]}
    steady_window_start_star: 255.0
    analysis:
      regimes: [steady]
      cutoffs: [0.01, 0.007, 0.005]
      min_frames: 20
      min_blocks: 3
      n_boot: 400
      seed: 12345
      # bootstrap blocks of 2 (not 5) integrated autocorrelation times: the precision stop ends a
      # run once V has >= 20 tau_int of its own in the window, but the slowest series the
      # analysis bootstraps (a layer's velocity, H(t), Z, the roughness) has a tau_int up to ~2x
      # that of V, so 5-tau_int blocks would leave fewer than min_blocks = 3 (measured: the paper
      # run at (26, 30) stopped at 318.7 sqrt(H/g) with 115 frames and tau_int = 9.3 frames)
      block_factor: 2.0
    fits: {gdot_max: 1.6, I_targets: [0.05, 0.1, 0.15], phi: null, mu_s: null}
    # `snakemake phase_boundaries --config preset=paper`: theta_start on the paper's own box
    # (L = 80 d, H ~ 64 d), with the deep preset's short onset runs (docs/phase-boundaries.md)
    phase_boundaries:
      boundaries: [theta_start]
      bog: [0, 10, 20, 30]
      theta_range: [14.0, 32.0]
      tolerance_deg: 0.25
      seeds: [1, 2]
      run:
        n_steps: 40000
        checkpoint_every: 10000
        regime: {window_star: 10.0, min_time_star: 20.0, accelerating_velocity_star: 0.5}
      check: {bog: [20], seeds: [1], length_factor: 2.0}
    resources: {runtime: 2880, mem_mb: 8000}
