# The pipeline. Each stage depends on exactly the code it runs and the parameter keys it reads, so a
# change to circle.* reruns quantize and what follows, tracking.* reruns track and what follows, and
# eval.* reruns evaluation only. Compose params.yaml from conf/ with `python -m stages.compose`.
# `check` comes first: it refuses a bad params.yaml before DVC deletes any other stage's outputs, and
# its output has the same bytes for every valid configuration (stages/check.py says why).
stages:
  check:
    cmd: python -m stages.check
    deps:
      - stages/check.py
      - stages/_common.py
      - fqhma/checks.py
      - fqhma/compute.py
      - fqhma/config.py
      - fqhma/data/datasets.py
      - fqhma/data/render.py
      - fqhma/data/silhouettes.py
      - fqhma/data/synthetic.py
      - fqhma/data/video.py
      - fqhma/evaluation/protocol.py
      - fqhma/fuzzy
      - fqhma/recognition/qnt.py
      - fqhma/recognition/baselines/__init__.py
      - fqhma/skeleton.py
      - fqhma/tracking/filter.py
      - fqhma/tracking/likelihood.py
      - fqhma/tracking/proposals.py
      - fqhma/tracking/resampling.py
      - fqhma/io.py
    params:
      - dataset
      - synthetic
      - extract
      - tracking
      - circle
      - qnt
      - eval
    outs:
      - reports/checked.txt:
          cache: false

  synthesize:
    cmd: python -m stages.synthesize
    deps:
      - reports/checked.txt
      - stages/synthesize.py
      - stages/_common.py
      - fqhma/config.py
      - fqhma/data/synthetic.py
      - fqhma/data/render.py
      - fqhma/data/wild.py
      - fqhma/data/body.py
      - fqhma/data/video.py
      - fqhma/skeleton.py
      - fqhma/io.py
    params:
      - synthetic
    outs:
      - data/synthetic

  download:
    cmd: python -m stages.download
    deps:
      - reports/checked.txt
      - stages/download.py
      - stages/_common.py
      - fqhma/config.py
      - fqhma/data/datasets.py
      - fqhma/data/download.py
      - fqhma/io.py
    params:
      - dataset.name
      - dataset.root
      - dataset.parts
      - dataset.download
    outs:
      - reports/download.json:
          cache: false

  extract:
    cmd: python -m stages.extract
    deps:
      - reports/checked.txt
      - ${dataset.root}
      - reports/download.json
      - stages/extract.py
      - stages/_common.py
      - fqhma/config.py
      - fqhma/compute.py
      - fqhma/data/datasets.py
      - fqhma/data/video.py
      - fqhma/data/silhouettes.py
      - fqhma/io.py
    params:
      - dataset.name
      - dataset.root
      - dataset.on_error
      - dataset.parts
      - dataset.masks_file
      - dataset.activities
      - dataset.scenarios
      - dataset.default_scenario
      - dataset.sequences_file
      - dataset.whole_clips
      - dataset.activity_names
      - extract
    outs:
      - data/silhouettes
    metrics:
      - reports/skipped.json:
          cache: false

  track:
    cmd: python -m stages.track
    deps:
      - reports/checked.txt
      - data/silhouettes
      - stages/track.py
      - stages/_common.py
      - fqhma/config.py
      - fqhma/compute.py
      - fqhma/tracking/filter.py
      - fqhma/tracking/likelihood.py
      - fqhma/tracking/proposals.py
      - fqhma/tracking/resampling.py
      - fqhma/tracking/seeds.py
      - fqhma/skeleton.py
      - fqhma/io.py
    # every tracking key (compute.*, where it runs, does not change the result: no stage lists it)
    params:
      - tracking.particles
      - tracking.seed
      - tracking.runs
      - tracking.skeleton
      - tracking.noise
      - tracking.damping
      - tracking.likelihood
      - tracking.init
      - tracking.limits
      - tracking.shoulder_stop
      - tracking.prior
      - tracking.min_area
      - tracking.lost_iou
      - tracking.reinit_after
      - tracking.scale
      - tracking.scale_window
      - tracking.scale_range
      - tracking.scale_rate
      - tracking.scale_change
      - tracking.resample_threshold
      - tracking.resampling
      - tracking.estimate
      - tracking.refine
      - tracking.refine_by
      - tracking.partitioned
      - tracking.layers
      - tracking.layer_noise
      - tracking.smooth
      - tracking.smooth_order
      - tracking.smooth_wrap
      - tracking.arm_proposals
      - tracking.leg_proposals
      - tracking.root_proposals
    outs:
      - data/tracks.parquet

  quantize:
    cmd: python -m stages.quantize
    deps:
      - reports/checked.txt
      - data/tracks.parquet
      - stages/quantize.py
      - stages/_common.py
      - fqhma/config.py
      - fqhma/fuzzy/circle.py
      - fqhma/fuzzy/numbers.py
      - fqhma/skeleton.py
      - fqhma/io.py
    params:
      - circle
      - tracking.skeleton
    outs:
      - data/states.parquet

  qnt:
    cmd: python -m stages.qnt
    deps:
      - reports/checked.txt
      - data/states.parquet
      - stages/qnt.py
      - stages/_common.py
      - fqhma/config.py
      - fqhma/fuzzy
      - fqhma/recognition/qnt.py
      - fqhma/skeleton.py
      - fqhma/io.py
    params:
      - circle
      - qnt
    outs:
      - data/qnt.parquet

  evaluate:
    foreach: ${dataset.sets}
    do:
      cmd: python -m stages.evaluate ${key}
      deps:
        - reports/checked.txt
        - data/qnt.parquet
        - data/tracks.parquet
        - data/silhouettes
        - stages/evaluate.py
        - stages/_common.py
        - fqhma/config.py
        - fqhma/evaluation/protocol.py
        - fqhma/evaluation/plots.py
        - fqhma/recognition/qnt.py
        - fqhma/recognition/baselines
        - fqhma/fuzzy
        - fqhma/skeleton.py
        - fqhma/io.py
      params:
        - eval
        - dataset.sets.${key}
      metrics:
        - metrics/${key}.json:
            cache: false
      plots:
        - plots/${key}/confusion.csv:
            cache: false
            template: confusion
            x: predicted
            y: actual
        - plots/${key}/roc.csv:
            cache: false
            template: simple
            x: fpr
            y: tpr
        - plots/${key}/confusion.png:
            cache: false
        - plots/${key}/roc.png:
            cache: false

  accuracy:
    cmd: python -m stages.accuracy
    deps:
      - reports/checked.txt
      - ${dataset.root}
      - data/tracks.parquet
      - data/silhouettes
      - stages/accuracy.py
      - stages/_common.py
      - fqhma/config.py
      - fqhma/evaluation/accuracy.py
      - fqhma/data/silhouettes.py
      - fqhma/evaluation/paper.py
      - fqhma/fuzzy/circle.py
      - fqhma/fuzzy/numbers.py
      - fqhma/skeleton.py
      - fqhma/io.py
    params:
      - dataset.root
      - tracking.skeleton
      - tracking.particles
      - circle
    metrics:
      - metrics/tracking.json:
          cache: false
      - metrics/quantization.json:
          cache: false

  report:
    cmd: python -m stages.report
    deps:
      - reports/checked.txt
      - metrics
      - plots
      - stages/report.py
      - stages/_common.py
      - conf/experiment/paper.yaml
      - fqhma/config.py
      - fqhma/data/datasets.py
      - fqhma/evaluation/report.py
      - fqhma/evaluation/paper.py
      - fqhma/evaluation/plots.py
      - fqhma/io.py
    params:
      - dataset
      - tracking
      - circle
      - qnt
      - eval
    outs:
      - reports/results.md:
          cache: false
