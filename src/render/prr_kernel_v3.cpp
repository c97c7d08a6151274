#define PX_PRR_ISA v3
#define PX_PRR_X86_64_V3 1
#include "render/prr_kernel.inc"
