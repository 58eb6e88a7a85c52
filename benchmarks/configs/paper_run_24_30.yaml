# The paper preset's run section (config.yaml, presets.paper.run) at (24 deg, Bo_g 30), for a
# developed flow on the paper's own box (docs/results.md): 109 000 steps = 121 sqrt(H/g) from
# rest, no precision stop, one thread and one strip.
#   chuteflow simulate --packing results/paper/packings/main.h5 --config benchmarks/configs/paper_run_24_30.yaml \
#       --out results/benchmarks/paper_box/runs/theta24.0_bog30_e0.00/run.h5
run:
  checkpoint_every: 10000
  contact:
    bog: 30.0
    k_r: 0.0005
    mu: 0.2
  dt: 0.0002
  n_steps: 109000
  record_every: 500
  regime:
    min_time_star: 200.0
    target_rel_error: 0.0
    window_star: 20.0
  solver:
    strips: 1
    threads: 1
  theta_deg: 24.0
