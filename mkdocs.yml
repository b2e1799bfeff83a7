site_name: arena-planners
site_description: Compare path planners and controllers on a two-robot laser-tag game seen by an overhead camera.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: sphinx
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - The course's game: course.md
  - Guides:
      - The world, the robot and the camera: guide/world.md
      - Seeing, planning, driving: guide/planning.md
      - Playing matches: guide/matches.md
      - Comparing your own way: guide/comparing.md
      - The config reference: guide/config.md
      - The results' columns: guide/results.md
      - Command line: guide/cli.md
  - Architecture: architecture.md
  - API reference:
      - planners: api/planners.md
      - vision: api/vision.md
      - control: api/control.md
      - arena, the game: api/game.md
      - arena, matches and agents: api/agents.md
      - arena, the comparison harness: api/compare.md
      - core: api/core.md
  - Benchmarks:
      - Tests and benchmarks: benchmarks/index.md
      - The default report: benchmarks/report.md
      - Vision: benchmarks/vision.md
      - Planners against OMPL: benchmarks/planners.md
      - Matches: benchmarks/matches.md
