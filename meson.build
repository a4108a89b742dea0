project('mtl', ['c', 'cpp'],
  version : '0.1.0',
  license : 'Apache-2.0',
  meson_version : '>=1.0',
  default_options : [
    'c_std=c11',
    'cpp_std=c++17',
    'warning_level=2',
    'buildtype=debugoptimized',
    'default_library=static',
    'b_ndebug=if-release',
  ])

cc = meson.get_compiler('c')
add_project_arguments(cc.get_supported_arguments([
    '-Wshadow', '-Wmissing-prototypes', '-Wundef', '-Wstrict-prototypes',
    '-Werror=implicit-function-declaration', '-Werror=incompatible-pointer-types',
    '-Werror=int-conversion', '-Wno-unused-parameter', '-D_POSIX_C_SOURCE=200809L',
    # Nothing reads errno after maths: without this, every sqrtf carries a
    # branch to a libm call for negative input, and no sqrt is vectorised.
    '-fno-math-errno',
  ]), language : 'c')

m_dep = cc.find_library('m', required : false)
thread_dep = dependency('threads')
zlib_dep = dependency('zlib')
oiio_dep = dependency('OpenImageIO', version : '>=2.4')
ocio_dep = dependency('OpenColorIO', version : '>=2.1')

datadir_mtl = get_option('prefix') / get_option('datadir') / 'mtl'
common_defines = [
  '-DMTL_SOURCE_DIR="' + meson.project_source_root() + '"',
  '-DMTL_DATA_DIR="' + datadir_mtl + '"',
]

inc_lang = include_directories('lang/include')
inc_runtime = include_directories('runtime/include')
inc_compiler = include_directories('compiler/include')

subdir('lang')
subdir('runtime')
subdir('compiler')
subdir('stdlib_materials')
subdir('examples')
subdir('tools')
subdir('tests')

pkg = import('pkgconfig')
pkg.generate(
  name : 'mtl',
  description : 'material-layering compiler and runtime (PxrSurface-style blocks)',
  libraries : [mtl_compiler_lib, mtl_lang_lib, mtl_runtime_lib, '-lstdc++'],
  subdirs : [],
)

summary({
  'OpenImageIO' : oiio_dep.version(),
  'OpenColorIO' : ocio_dep.version(),
  'zlib' : zlib_dep.version(),
  'stdlib dir' : datadir_mtl / 'stdlib',
}, section : 'Dependencies')
