mtl_compiler_sources = files(
  'src/compiler.c',
  'src/resolve.c',
  'src/eval.c',
  'src/lower.c',
  'src/pattern_ir.c',
  'src/texture.c',
  'src/sandbox.c',
  'src/sandbox_walk.c',
  'src/limits.c',
)
# texture.c reads image headers through the runtime's OpenImageIO module
# (runtime/src/preview/image_io.h, an internal header).
mtl_compiler_lib = library('mtl_compiler', mtl_compiler_sources,
  include_directories : [inc_compiler, include_directories('../runtime/src/preview')],
  c_args : common_defines,
  dependencies : [mtl_lang_dep, mtl_runtime_dep],
  install : true)
mtl_compiler_dep = declare_dependency(link_with : mtl_compiler_lib,
  include_directories : inc_compiler,
  dependencies : [mtl_lang_dep, mtl_runtime_dep])
install_headers('include/mtl/compiler.h', subdir : 'mtl')

mtl_exe = executable('mtl', files('src/main.c', 'src/cli_args.c', 'src/cli_commands.c',
                                  'src/cli_eval.c', 'src/cli_bench.c',
                                  'src/cli_preview.c', 'src/cli_texgen.c', 'src/cli_b2r.c',
                                  'src/cli_sandbox.c'),
  c_args : common_defines + ['-DMTL_VERSION="' + meson.project_version() + '"'],
  dependencies : [mtl_compiler_dep],
  install : true)
