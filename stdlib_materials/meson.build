install_subdir('.', install_dir : get_option('datadir') / 'mtl' / 'stdlib',
  exclude_files : ['meson.build'], strip_directory : true)
