#define PX_WARP_ISA v3
#define PX_WARP_X86_64_V3 1
#include "warp/warp_kernel.inc"
