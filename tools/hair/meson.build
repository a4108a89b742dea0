# tools/hair: mtl_hair_fit, the fit of the multiple-scattering colour
# inversion to simulated hair volumes (docs/hair.md). hair_volume.c is also
# linked by tests/hair/test_hair_volume.
hair_volume_src = files('hair_volume.c')
inc_hair_tool = include_directories('.')
mtl_hair_fit = executable('mtl_hair_fit', files('mtl_hair_fit.c'), hair_volume_src,
  c_args : common_defines,
  dependencies : [mtl_runtime_dep, m_dep])
