# Preview tests: the OIIO image shim and the environment light.
inc_preview = include_directories('../../runtime/src/preview')
foreach t : ['test_image_io', 'test_envmap', 'test_hair_scene']
  exe = executable(t, t + '.c',
    include_directories : [inc_tests, inc_preview],
    c_args : common_defines,
    dependencies : [mtl_runtime_dep])
  test(t, exe, suite : 'preview', timeout : 120)
endforeach

# The preview renderer: furnace, determinism and API behaviour, the layer-mask
# AOVs, render regression against tests/preview/ref/ (regenerate with
# make_refs.sh).
foreach t : ['test_preview_furnace', 'test_preview_threads', 'test_preview_masks',
             'test_preview_regress', 'test_preview_pattern', 'test_preview_subsurface',
             'test_preview_hair']
  exe = executable(t, t + '.c',
    include_directories : [inc_tests, inc_preview],
    c_args : common_defines,
    dependencies : [mtl_compiler_dep])
  test(t, exe, suite : 'preview', timeout : 300)
endforeach

# `mtl preview` on the command line: outputs, determinism, bad input, Ctrl-C.
test('test_preview_cli', find_program('sh'),
  args : [files('test_preview_cli.sh'), mtl_exe.full_path(), meson.project_source_root()],
  depends : mtl_exe,
  suite : 'preview', timeout : 120)

# Textured materials: per-block texture bindings in the library and in
# `mtl preview`, and a texture deleted after compilation (one warning, magenta).
test_preview_textures_exe = executable('test_preview_textures', 'test_preview_textures.c',
  include_directories : [inc_tests, inc_preview],
  c_args : common_defines,
  dependencies : [mtl_compiler_dep])
test('test_preview_textures', test_preview_textures_exe,
  args : [mtl_exe.full_path(), meson.current_build_dir() / 'textures-work'],
  depends : mtl_exe,
  env : ['MTL_TEXTURE_CACHE=' + meson.current_build_dir() / 'textures-cache'],
  suite : 'preview', timeout : 120)
