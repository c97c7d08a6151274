#define PX_PRR_ISA v4
#define PX_PRR_X86_64_V4 1
#include "render/prr_kernel.inc"
