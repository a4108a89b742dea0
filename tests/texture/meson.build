# Texture system (mtl/texture.h) over the OIIO module, with its own cache
# folder in the build tree.
inc_texture_src = include_directories('../../runtime/src')
texture_cache_env = ['MTL_TEXTURE_CACHE=' + meson.current_build_dir() / 'cache']
test_texture_exe = executable('test_texture', 'test_texture.c',
  include_directories : [inc_tests, inc_texture_src],
  c_args : common_defines,
  dependencies : [mtl_runtime_dep])
test('test_texture', test_texture_exe, args : [meson.current_build_dir()],
  env : texture_cache_env, suite : 'texture', timeout : 120)
