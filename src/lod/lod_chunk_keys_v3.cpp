#define PX_LOD_ISA v3
#define PX_LOD_X86_64_V3 1
#include "lod/lod_chunk_keys.inc"
