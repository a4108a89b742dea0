# compiler tests are added here.

# The command-line driver: exit statuses, help, -o/info round trips, --set.
test('cli', find_program('sh'),
  args : [files('cli_test.sh'), mtl_exe.full_path(), meson.project_source_root()],
  depends : mtl_exe,
  suite : 'compiler')

# meson install into a scratch prefix; an example program builds against it.
# A sanitized build installs sanitized libraries: the example links with the same flag.
sanitize_flag = get_option('b_sanitize') == 'none' ? '' : '-fsanitize=' + get_option('b_sanitize')
test('install', find_program('sh'),
  args : [files('install_test.sh'), meson.project_build_root(), meson.project_source_root(),
    sanitize_flag],
  depends : [mtl_exe, batch_compile_exe],
  suite : 'compiler', timeout : 120)

# The BSDF commands: `mtl eval`, `mtl albedo` (a white Lambert's value, pdfs and
# albedo with both estimators), `mtl bench`, their usage errors.
test('cli_bsdf', find_program('sh'),
  args : [files('cli_bsdf_test.sh'), mtl_exe.full_path(), meson.project_source_root()],
  depends : mtl_exe,
  suite : 'compiler', timeout : 300)

# --sandbox: imports and textures outside the given folders are refused ('..',
# absolute paths, symbolic links, -I folders), for check, compile, preview and
# .mtlb blocks.
test('sandbox', find_program('sh'),
  args : [files('sandbox_test.sh'), mtl_exe.full_path(), meson.project_source_root()],
  depends : mtl_exe,
  suite : 'compiler', timeout : 120)

# The compile limits (mtl/compiler.h MTL_COMPILE_MAX_*, mtl/lang.h): at each a
# file compiles, one past it fails with an error naming the limit.
test_limits_exe = executable('test_limits', 'test_limits.c',
  include_directories : inc_tests,
  c_args : common_defines,
  dependencies : [mtl_compiler_dep])
test('test_limits', test_limits_exe, suite : 'compiler', timeout : 120)
