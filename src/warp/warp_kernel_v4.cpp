#define PX_WARP_ISA v4
#define PX_WARP_X86_64_V4 1
#include "warp/warp_kernel.inc"
