# compiler tests are added here.

# The command-line driver: exit statuses, help, -o/info round trips, --set.
test('cli', find_program('sh'),
  args : [files('cli_test.sh'), mtl_exe.full_path(), meson.project_source_root()],
  depends : mtl_exe,
  suite : 'compiler')

# meson install into a scratch prefix; an example program builds against it.
test('install', find_program('sh'),
  args : [files('install_test.sh'), meson.project_build_root(), meson.project_source_root()],
  depends : [mtl_exe, batch_compile_exe],
  suite : 'compiler', timeout : 120)
