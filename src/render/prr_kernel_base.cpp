#define PX_PRR_ISA base
#include "render/prr_kernel.inc"
