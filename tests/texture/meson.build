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

# Bump-To-Roughness against a supersampled reference (tests/texture/b2r_study.sh
# makes the maps with mtl texgen and mtl b2r, then runs test_b2r).
test_b2r_exe = executable('test_b2r', 'test_b2r.c',
  include_directories : [inc_tests, include_directories('../../runtime/src/lobes')],
  c_args : common_defines,
  dependencies : [mtl_runtime_dep])
test('test_b2r', find_program('sh'),
  args : [files('b2r_study.sh'), mtl_exe.full_path(), test_b2r_exe.full_path(),
          meson.current_build_dir() / 'b2r-work'],
  depends : [mtl_exe, test_b2r_exe],
  env : texture_cache_env, suite : 'texture', timeout : 120)

# mtl texgen and mtl b2r on the command line.
test('test_texgen_cli', find_program('sh'),
  args : [files('test_texgen_cli.sh'), mtl_exe.full_path(),
          meson.current_build_dir() / 'texgen-work'],
  depends : mtl_exe, suite : 'texture', timeout : 120)

# The pure B2R functions (runtime/src/lobes/b2r.c).
test_b2r_math_exe = executable('test_b2r_math', 'test_b2r_math.c',
  include_directories : [inc_tests, include_directories('../../runtime/src/lobes')],
  c_args : common_defines,
  dependencies : [mtl_runtime_dep])
test('test_b2r_math', test_b2r_math_exe, suite : 'texture', timeout : 60)

# mtl_texture_bind: a compiled block's texture table opened in a texture
# system, evaluated per uv, and a texture deleted after compilation.
test_texture_bind_exe = executable('test_texture_bind', 'test_texture_bind.c',
  include_directories : [inc_tests],
  c_args : common_defines,
  dependencies : [mtl_compiler_dep])
test('test_texture_bind', test_texture_bind_exe,
  args : [meson.current_build_dir() / 'bind-work'],
  env : texture_cache_env, suite : 'texture', timeout : 60)

# mtl_texture_open refuses absurd sizes (a PNG header claiming 200000 x 200000,
# a MIP texture past MTL_TEXTURE_MAX_SIDE) with a message naming the file.
test_texture_limits_exe = executable('test_texture_limits', 'test_texture_limits.c',
  include_directories : inc_tests,
  c_args : common_defines,
  dependencies : [mtl_runtime_dep, zlib_dep])
test('test_texture_limits', test_texture_limits_exe, args : [meson.current_build_dir()],
  env : texture_cache_env, suite : 'texture', timeout : 120)

# Bump-To-Roughness through the compiler, the pattern program, the texture
# binding and mtl_bsdf_*, against the pure b2r_combine + specular lobe.
test_b2r_bsdf_exe = executable('test_b2r_bsdf', 'test_b2r_bsdf.c',
  include_directories : [inc_tests, include_directories('../../runtime/src/lobes')],
  c_args : common_defines,
  dependencies : [mtl_compiler_dep])
test('test_b2r_bsdf', find_program('sh'),
  args : [files('b2r_bsdf.sh'), mtl_exe.full_path(), test_b2r_bsdf_exe.full_path(),
          meson.current_build_dir() / 'b2r-bsdf-work'],
  depends : [mtl_exe, test_b2r_bsdf_exe],
  env : texture_cache_env, suite : 'texture', timeout : 120)
