mtl_runtime_sources = files(
  'src/error.c',
  'src/schema.c',
  'src/suggest.c',
  'src/block.c',
  'src/block_io.c',
  'src/block_json.c',
  'src/block_program.c',
  'src/pattern.c',
  'src/ocio_shim.cpp',
  'src/texture.c',
  'src/bsdf.c',
  'src/lobes/fresnel.c',
  'src/lobes/microfacet.c',
  'src/lobes/specular.c',
  'src/lobes/glass.c',
  'src/lobes/diffuse.c',
  'src/lobes/back_diffuse.c',
  'src/lobes/fibre.c',
  'src/lobes/fuzz.c',
  'src/lobes/iridescence.c',
  'src/lobes/subsurface.c',
  'src/lobes/single_scatter.c',
  'src/lobes/energy.c', 'src/lobes/energy_tables.c', 'src/lobes/energy_trap_table.c',
  'src/lobes/layering.c',
  'src/lobes/b2r.c',
  'src/hair/hair.c',
  'src/hair/hair_invert.c',
  'src/hair_block.c',
  'src/subsurface/bssrdf.c',
  'src/subsurface/profiles.c',
  'src/subsurface/walk.c',
  'src/subsurface/walk_table.c',
  'src/preview/image_io_loader.c',
  'src/preview/envmap.c',
  'src/preview/scene.c',
  'src/preview/hair_scene.c',
  'src/preview/integrator.c',
  'src/preview/preview.c',
)
# OpenImageIO lives in a module loaded on first use (image_io_loader.c):
# linking it costs every program about 0.3 s of start-up.
mtl_module_dir = get_option('prefix') / get_option('libdir') / 'mtl'
mtl_image_module = shared_module('mtl_image', 'src/preview/image_io.cpp', 'src/preview/oiio_common.cpp', 'src/texture_io.cpp', 'src/error.c',
  include_directories : inc_runtime,
  c_args : common_defines,
  cpp_args : common_defines,
  gnu_symbol_visibility : 'hidden',
  dependencies : [oiio_dep],
  install : true,
  install_dir : get_option('libdir') / 'mtl')
dl_dep = dependency('dl')
mtl_runtime_lib = library('mtl_runtime', mtl_runtime_sources,
  include_directories : inc_runtime,
  c_args : common_defines + [
    '-DMTL_MODULE_DIR="' + mtl_module_dir + '"',
    '-DMTL_BUILD_MODULE_DIR="' + meson.current_build_dir() + '"',
  ],
  cpp_args : common_defines,
  dependencies : [zlib_dep, ocio_dep, m_dep, thread_dep, dl_dep],
  install : true)
mtl_runtime_dep = declare_dependency(link_with : mtl_runtime_lib,
  include_directories : inc_runtime,
  dependencies : [zlib_dep, ocio_dep, m_dep, thread_dep, dl_dep])
install_headers('include/mtl/schema.h', 'include/mtl/block.h', 'include/mtl/error.h',
  'include/mtl/color.h', 'include/mtl/bsdf.h', 'include/mtl/suggest.h', 'include/mtl/pattern.h',
  'include/mtl/bssrdf.h', 'include/mtl/hair.h', 'include/mtl/hair_block.h', subdir : 'mtl')
install_headers('include/mtl/preview.h', 'include/mtl/texture.h', subdir : 'mtl')
install_data('config.ocio', install_dir : get_option('datadir') / 'mtl')
