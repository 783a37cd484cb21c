site_name: hid
site_description: From actuator recordings to a safe, accurate hybrid test
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
nav:
  - Home: index.md
  - User guide:
      - Loudspeaker Thiele-Small with added masses: guide/loudspeaker.md
      - Decay tests: guide/decay.md
      - Actuator identification, current and voltage mode: guide/actuator.md
      - Controller design: guide/design.md
      - Rehearsing the hybrid test: guide/rehearsal.md
      - The vRTHS benchmark: guide/vrths.md
  - File formats: formats.md
  - Architecture: architecture.md
  - Contributing: contributing.md
  - API reference:
      - Reading data: reference/io.md
      - Data types: reference/data.md
      - Identification: reference/identification.md
      - Design: reference/design.md
      - Simulation: reference/simulation.md
      - Reports and the pipeline: reference/reports.md
      - Errors: reference/errors.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
            merge_init_into_class: true
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
markdown_extensions:
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - tables
  - pymdownx.snippets:
      check_paths: true
