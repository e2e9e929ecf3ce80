site_name: dahm
site_description: Obstacle avoidance for discretely actuated hyper-redundant manipulators
docs_dir: docs
site_dir: build/site
strict: true

# Pages the lead will fold into algorithm.md: built, but not in the nav (no warning for that).
theme:
  name: mkdocs
  highlightjs: false   # it would load highlight.js from outside the site
  navigation_depth: 3

markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - fenced_code

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            # The option defaults dahm reads from its core, shown as values (needs dahm installed).
            extensions: [scripts/griffe_defaults.py]
            filters: ["!^_"]
            docstring_style: google
            show_source: false
            show_if_no_docstring: true
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            heading_level: 2
            merge_init_into_class: true

nav:
  - Home: index.md
  - Algorithm: algorithm.md
  - How-to:
      - Solve one problem: howto/solve-one.md
      - Your own manipulator: howto/own-manipulator.md
      - Reproduce the paper: howto/reproduce-paper.md
      - Give the obstacles: howto/obstacles.md
      - Solve many problems at once: howto/many-problems.md
      - See it (the viewer): howto/view.md
      - Compare two designs: howto/compare-designs.md
      - Get there (plans and tracks): howto/plan.md
  - API reference:
      - The API in brief: api/index.md
      - dahm.solve: api/solve.md
      - dahm.Options: api/options.md
      - dahm.solve_batch: api/solve_batch.md
      - dahm.Batch: api/batch.md
      - dahm.real_targets: api/real_targets.md
      - dahm.evaluate: api/evaluate.md
      - dahm.distance: api/distance.md
      - dahm.Manipulator: api/manipulator.md
      - dahm.Module: api/module.md
      - dahm.ObstacleGrid: api/obstacle_grid.md
      - dahm.Obstacles: api/obstacles.md
      - dahm.Box: api/box.md
      - dahm.Ball: api/ball.md
      - dahm.Capsule: api/capsule.md
      - dahm.ConvexHull: api/convex_hull.md
      - dahm.Polygon: api/polygon.md
      - dahm.Mesh: api/mesh.md
      - dahm.load_scene, dahm.Scene: api/load_scene.md
      - dahm.Solution: api/solution.md
      - dahm.TraceStep: api/trace_step.md
      - Errors and warnings: api/errors.md
      - dahm.METHODS: api/methods.md
      - dahm.workspace, dahm.Workspace: api/workspace.md
      - dahm.view: api/view.md
      - dahm.plan, dahm.Plan: api/plan.md
      - dahm.track, dahm.Track: api/track.md
      - dahm.plot: api/plot.md
      - dahm.reference: api/reference.md
