mtl_runtime_sources = files(
  'src/error.c',
  'src/schema.c',
  'src/block.c',
  'src/block_io.c',
  'src/block_json.c',
  'src/ocio_shim.cpp',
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
  'include/mtl/color.h', subdir : 'mtl')
install_data('config.ocio', install_dir : get_option('datadir') / 'mtl')
