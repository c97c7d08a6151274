#define PX_WARP_ISA base
#include "warp/warp_kernel.inc"
