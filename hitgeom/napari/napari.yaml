name: hitgeom
display_name: hitgeom
contributions:
  commands:
    - id: hitgeom.get_reader
      python_name: hitgeom.napari._reader:get_reader
      title: Open a label stack or a hitgeom measure output
    - id: hitgeom.widget
      python_name: hitgeom.napari._widget:HitgeomWidget
      title: Interfacial tension (measure and estimate)
    - id: hitgeom.example_stack
      python_name: hitgeom.napari._sample:example_stack
      title: hitgeom example stack
  readers:
    - command: hitgeom.get_reader
      accepts_directories: true
      filename_patterns: ["*.tif", "*.tiff", "*.h5", "*.hdf5", "*.zarr", "*.npy", "*.npz", "*"]
  widgets:
    - command: hitgeom.widget
      display_name: Interfacial tension
  sample_data:
    - key: example_stack
      display_name: Example stack (simulated bilayer, sigma = 0.8)
      command: hitgeom.example_stack
