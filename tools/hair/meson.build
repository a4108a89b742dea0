# tools/hair: mtl_hair_fit, the fit of the slab inversion
# (mtl_hair_sigma_a_from_slab_color) to a simulated semi-infinite slab, and
# mtl_hair_groom, the perceived colour of the preview's groom and the fit of
# hairColorSource volume's inversion to it (docs/hair.md). hair_volume.c (the slab) and
# groom.c (the preview's ball of fibres, through the preview's own integrator)
# are also linked by tests/hair.
hair_volume_src = files('hair_volume.c')
hair_groom_src = files('groom.c')
inc_hair_tool = include_directories('.', '../../runtime/src/preview')
mtl_hair_fit = executable('mtl_hair_fit', files('mtl_hair_fit.c'), hair_volume_src,
  c_args : common_defines,
  dependencies : [mtl_runtime_dep, m_dep])
mtl_hair_groom = executable('mtl_hair_groom', files('mtl_hair_groom.c'), hair_groom_src,
  include_directories : inc_hair_tool,
  c_args : common_defines,
  dependencies : [mtl_runtime_dep, m_dep, thread_dep])
