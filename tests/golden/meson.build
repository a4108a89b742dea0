golden_script = files('check.sh')
test('golden-json', find_program('sh'),
  args : [golden_script, mtl_exe.full_path(), meson.project_source_root(), 'json'],
  depends : mtl_exe, suite : 'stdlib')
test('bad-inputs', find_program('sh'),
  args : [golden_script, mtl_exe.full_path(), meson.project_source_root(), 'bad'],
  depends : mtl_exe, suite : 'compiler')
