/* placeholder */ extern int mtl_ocio_placeholder; int mtl_ocio_placeholder;
