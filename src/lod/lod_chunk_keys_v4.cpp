#define PX_LOD_ISA v4
#define PX_LOD_X86_64_V4 1
#include "lod/lod_chunk_keys.inc"
