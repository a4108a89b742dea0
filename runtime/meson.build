mtl_runtime_sources = files(
  'src/error.c',
  'src/schema.c',
  'src/block.c',
  'src/block_io.c',
  'src/block_json.c',
  'src/ocio_shim.cpp',
  'src/bsdf.c',
  'src/lobes/fresnel.c',
  'src/lobes/microfacet.c',
  'src/lobes/specular.c',
  'src/lobes/glass.c',
  'src/lobes/diffuse.c',
  'src/lobes/back_diffuse.c',
  'src/lobes/fuzz.c',
  'src/lobes/iridescence.c',
  'src/lobes/subsurface.c',
  'src/lobes/single_scatter.c',
  'src/preview/image_io.cpp',
  'src/preview/envmap.c',
  'src/preview/scene.c',
  'src/preview/integrator.c',
  'src/preview/preview.c',
)
mtl_runtime_lib = library('mtl_runtime', mtl_runtime_sources,
  include_directories : inc_runtime,
  c_args : common_defines,
  cpp_args : common_defines,
  dependencies : [zlib_dep, ocio_dep, oiio_dep, m_dep, thread_dep],
  install : true)
mtl_runtime_dep = declare_dependency(link_with : mtl_runtime_lib,
  include_directories : inc_runtime,
  dependencies : [zlib_dep, ocio_dep, oiio_dep, m_dep, thread_dep])
install_headers('include/mtl/schema.h', 'include/mtl/block.h', 'include/mtl/error.h',
  'include/mtl/color.h', 'include/mtl/bsdf.h', subdir : 'mtl')
install_headers('include/mtl/preview.h', subdir : 'mtl')
install_data('config.ocio', install_dir : get_option('datadir') / 'mtl')
