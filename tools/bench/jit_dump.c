// LD_PRELOAD helper of tools/bench/jit_profile.sh: lavapipe compiles shaders to machine code in
// anonymous memory, which perf samples but cannot disassemble. This library interposes
// vkDestroyPipeline and, on each of the first 8 calls (the pipelines are still alive then), copies
// every anonymous executable mapping to $VIRCAM_JIT_DUMP_DIR/<call>_<start>_<end>.bin, where
// perf's sample addresses can be matched to the code.
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void (*DestroyPipeline)(void*, uint64_t, const void*);

static void DumpMappings(int call) {
  const char* dir = getenv("VIRCAM_JIT_DUMP_DIR");
  FILE* maps = fopen("/proc/self/maps", "r");
  if (!dir || !maps) return;
  char line[512];
  while (fgets(line, sizeof line, maps)) {
    unsigned long start, end, offset, inode;
    char perms[8], dev[16];
    if (sscanf(line, "%lx-%lx %7s %lx %15s %lu", &start, &end, perms, &offset, dev, &inode) != 6) continue;
    if (perms[2] != 'x' || inode != 0 || strchr(line, '[')) continue;  // file-backed, [vdso], ...
    char name[1024];
    snprintf(name, sizeof name, "%s/%d_%lx_%lx.bin", dir, call, start, end);
    FILE* out = fopen(name, "wb");
    if (!out) continue;
    fwrite((const void*)start, 1, end - start, out);
    fclose(out);
  }
  fclose(maps);
}

void vkDestroyPipeline(void* device, uint64_t pipeline, const void* allocator) {
  static DestroyPipeline real = NULL;
  static int calls = 0;
  if (!real) real = (DestroyPipeline)dlsym(RTLD_NEXT, "vkDestroyPipeline");
  if (calls < 8) DumpMappings(calls);
  ++calls;
  real(device, pipeline, allocator);
}
