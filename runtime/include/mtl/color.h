#ifndef MTL_COLOR_H
#define MTL_COLOR_H
#endif
