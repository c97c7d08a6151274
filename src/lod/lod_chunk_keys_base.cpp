#define PX_LOD_ISA base
#include "lod/lod_chunk_keys.inc"
