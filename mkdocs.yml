# The docs site: `mkdocs build --strict` (pip install '.[docs]'); .ci/run builds it on every run.
site_name: Raytracer
site_description: An interactive GPU raytracer in Python, after a Computer Graphics term paper
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
not_in_nav: |
  data/*.md
hooks:
  - docs/hooks/readme_index.py  # the front page is README.md
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-4, name: Light mode}
validation:  # every link must resolve: broken ones fail the strict build
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - toc: {permalink: true}
  - admonition
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
plugins:
  - search
  - autorefs
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            docstring_style: google
            show_signature_annotations: true
            separate_signature: true
            show_if_no_docstring: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Using it:
      - The window, controls and replays: controls.md
      - The panel and the inspector: panel-and-inspector.md
      - Scenes and meshes: scenes-and-meshes.md
      - Scene file format: scene-format.md
      - Materials and textures: materials.md
      - Environment maps and tone mapping: environment.md
      - Headless and GPU: headless.md
      - Running on a GPU: gpu.md
      - The Python API: python-api.md
      - API reference: api-reference.md
      - The notebook: notebook.md
      - Distributed rendering: distributed.md
  - How it works:
      - The model: model.md
      - Accuracy: accuracy.md
      - Numerical stability: stability.md
      - Robustness: robustness.md
      - Performance: performance.md
      - Error against run time: report.md
  - Development:
      - Tests and layout: development.md
