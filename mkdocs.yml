site_name: photometria
site_description: Illumination and shading, from Lambert's Photometria (1760) to Kajiya's rendering equation (1986)
docs_dir: docs
theme:
  name: mkdocs
  navigation_depth: 3
strict: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Conventions and units: conventions.md
  - Reflection models:
      - Lambert: models/lambert.md
      - Phong: models/phong.md
      - Blinn-Phong: models/blinn-phong.md
      - Normalized BRDFs: models/normalized.md
  - Shading and normals: shading.md
  - Light sources:
      - Point: lights/point.md
      - Spot: lights/spot.md
      - Directional: lights/directional.md
      - Area and emissive: lights/area.md
      - Ambient: lights/ambient.md
  - Renderers:
      - Raster: renderers/raster.md
      - Path tracer: renderers/path.md
  - Scene file: scene-format.md
  - Command line: cli.md
  - Python API: python-api.md
  - Parameters by name: parameters.md
  - Render sessions: sessions.md
  - AOVs: aovs.md
  - Passes: passes.md
  - Viewer: viewer.md
  - Sweeps and Dask: sweeps.md
  - Figures: figures.md
  - Images and tone maps: images.md
  - Bad input and errors: errors.md
  - Compiled kernels: compilation.md
  - How the code is laid out: architecture.md
