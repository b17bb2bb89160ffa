/*
 * hugepages.c - large fresh allocations backed by huge pages where the kernel offers them.
 *
 * A bind writes a few large arrays once, into memory it has just allocated: the factor
 * (1.2 GB at 1M vertices), L and L^2. On a kernel whose transparent huge pages are
 * "madvise" (Debian's default), every 4 KB page of such an array costs a page fault on its
 * first write: in a 1M-vertex bind a fifth of the time, a third of the factorization's
 * with CHOLMOD clearing the factor (bench/README.md). Advising the kernel before the first
 * write makes them 2 MB pages: 512 times fewer faults. The values are untouched, so every
 * result keeps its bits; only the calling handle's own memory is advised (no process-wide
 * setting). Elsewhere (no MADV_HUGEPAGE) this does nothing.
 */
#define _GNU_SOURCE
#include "internal.h"

#include <stdint.h>
#include <sys/mman.h>

#define EL_HUGE_PAGE ((uintptr_t)2 << 20)

void el_advise_huge_pages(void *p, size_t bytes)
{
#ifdef MADV_HUGEPAGE
  if (p == NULL || bytes < 2 * EL_HUGE_PAGE) {
    return;
  }
  /* the whole huge pages inside [p, p + bytes) */
  const uintptr_t lo = ((uintptr_t)p + EL_HUGE_PAGE - 1) & ~(EL_HUGE_PAGE - 1);
  const uintptr_t hi = ((uintptr_t)p + bytes) & ~(EL_HUGE_PAGE - 1);
  if (hi > lo) {
    (void)madvise((void *)lo, hi - lo, MADV_HUGEPAGE); /* advice: a refusal changes nothing */
  }
#else
  (void)p;
  (void)bytes;
#endif
}
