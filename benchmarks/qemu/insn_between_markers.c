/*
 * insn_between_markers.c: a QEMU TCG plugin (plugin API v1, Debian's qemu 7.2) that counts
 * the guest instructions executed between calls of two marker functions, the repeatable ARM
 * stand-in for cycles of issue 13 (docs/benchmarks.md, "Instructions per call on ARM").
 * Build: cc -O2 -fPIC -shared -fvisibility=hidden -o libinsn_between_markers.so insn_between_markers.c
 * Run:   qemu-arm -plugin ./libinsn_between_markers.so[,ARG=VALUE...] -d plugin BIN [ARGS]
 *
 * The guest program (benchmarks/qemu/gust_bench_markers.hpp) calls
 *     gust_bench_begin(id); <measured code>; gust_bench_end(id);
 * and each marker does exactly one store, to gust_bench_slots[id], a 256-byte array aligned
 * to 256 bytes, so the low byte of the store's address is the id (0..255). Intervals of
 * different ids may interleave or nest; an id's interval is from the begin marker's store to
 * the end marker's store, so it includes a constant marker overhead (measure it with an empty
 * begin/end pair and subtract it: the benchmarks use id 0 for that).
 *
 * Arguments (comma separated after the plugin path, qemu 7.2 syntax `arg=value`):
 *   begin=0xADDR, end=0xADDR   entry addresses of the markers (`nm BIN`; the Thumb bit is
 *                              ignored). Without them the markers are found by symbol name,
 *                              which needs an unstripped binary:
 *   begin_sym=NAME, end_sym=NAME  default gust_bench_begin / gust_bench_end
 *   calls=on                   also print every interval as it ends ("gust-insn-call ...")
 *   profile=ID                 also attribute the instructions executed inside id ID's intervals
 *                              to the symbol of each translated block (C++ names mangled: pipe
 *                              through c++filt), printed at exit as "gust-insn-profile ..." lines,
 *                              largest first; block-granular (a block left early counts whole)
 * Output, through qemu's log (`-d plugin`, stderr unless `-D FILE`), at exit, one line per id:
 *   gust-insn id=3 calls=1599 mean=36700.7 median=36736 p99=36744 min=35995 max=36744 total=58684439
 * (median = the lower middle value, p99 = the value at rank floor(0.99 (calls - 1)) of the sorted
 * intervals).
 *
 * Counting: an inline add on every guest instruction (exact, unlike per-block counts, when a
 * block is left early). One vCPU is assumed (qemu-user with a single-threaded guest, or a
 * single-core board in system mode).
 *
 * No QEMU header is installed by Debian, so the few API v1 declarations used are written here.
 */
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- The part of QEMU's plugin API v1 this plugin uses (declared here, see above). ---- */
#define GUST_PLUGIN_EXPORT __attribute__((visibility("default")))
typedef uint64_t qemu_plugin_id_t;
typedef uint32_t qemu_plugin_meminfo_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
typedef struct {
  const char *target_name;
  struct {
    int min, cur;
  } version;
  bool system_emulation;
  /* followed by a union the plugin does not read */
} qemu_info_t;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_mem_rw { QEMU_PLUGIN_MEM_R = 1, QEMU_PLUGIN_MEM_W, QEMU_PLUGIN_MEM_RW };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_vcpu_mem_cb_t)(unsigned int vcpu_index, qemu_plugin_meminfo_t info, uint64_t vaddr,
                                          void *userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
const char *qemu_plugin_insn_symbol(const struct qemu_plugin_insn *insn);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb *tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *insn, enum qemu_plugin_op op, void *ptr,
                                                uint64_t imm);
void qemu_plugin_register_vcpu_mem_cb(struct qemu_plugin_insn *insn, qemu_plugin_vcpu_mem_cb_t cb,
                                      enum qemu_plugin_cb_flags flags, enum qemu_plugin_mem_rw rw, void *userdata);
bool qemu_plugin_mem_is_store(qemu_plugin_meminfo_t info);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);

GUST_PLUGIN_EXPORT int qemu_plugin_version = 1;
GUST_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv);

/* ---- The counter. ---- */
enum { kIds = 256 };
struct IdStats {
  uint64_t start;  /* counter at the begin marker's store */
  bool open;
  uint64_t calls, total, min, max;
  uint64_t unmatched; /* ends without a begin, or begins while open */
  uint64_t *all;      /* every interval, for the median and p99 (grown as needed) */
  size_t cap;
};

static uint64_t g_insns;  /* guest instructions executed so far (inline adds) */
static struct IdStats g_stats[kIds];
static uint64_t g_begin_addr, g_end_addr;
static bool g_have_addr;
static const char *g_begin_sym = "gust_bench_begin";
static const char *g_end_sym = "gust_bench_end";
static bool g_print_calls;
static char g_role_begin, g_role_end; /* addresses used as userdata tags */

/* Profile of one id's intervals: instructions per symbol (a small open-addressing table keyed
   by the symbol string's address, which qemu keeps for the plugin's lifetime). */
enum { kSyms = 8192 };
struct SymCount {
  const char *sym;
  uint64_t insns;
};
struct TbInfo {
  struct SymCount *sym;
  uint64_t n;
};
static int g_profile_id = -1;
static struct SymCount g_syms[kSyms];
static struct SymCount g_sym_overflow = {"(symbol table full)", 0};
static struct SymCount g_sym_unknown = {"(no symbol)", 0};

static struct SymCount *sym_entry(const char *sym) {
  if (sym == NULL) return &g_sym_unknown;
  size_t h = ((uintptr_t)sym >> 3) & (kSyms - 1);
  for (size_t probe = 0; probe < kSyms; ++probe, h = (h + 1) & (kSyms - 1)) {
    if (g_syms[h].sym == sym) return &g_syms[h];
    if (g_syms[h].sym == NULL) {
      g_syms[h].sym = sym;
      return &g_syms[h];
    }
  }
  return &g_sym_overflow;
}

static void out(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void out(const char *fmt, ...) {
  char buf[4096]; /* long enough for a mangled Eigen name; longer ones are cut, the line kept */
  va_list ap;
  va_start(ap, fmt);
  const int n = vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  if (n >= (int)sizeof buf) buf[sizeof buf - 2] = '\n';
  qemu_plugin_outs(buf);
}

static void on_marker_store(unsigned int vcpu, qemu_plugin_meminfo_t info, uint64_t vaddr, void *role) {
  (void)vcpu;
  /* qemu 7.2 calls memory callbacks for loads too whatever the rw filter: the markers' own
     loads (a literal-pool address on armv7) are not the store that carries the id. */
  if (!qemu_plugin_mem_is_store(info)) return;
  struct IdStats *s = &g_stats[vaddr & (kIds - 1)];
  const uint64_t now = g_insns;
  if (role == &g_role_begin) {
    if (s->open) ++s->unmatched;
    s->open = true;
    s->start = now;
    return;
  }
  if (!s->open) {
    ++s->unmatched;
    return;
  }
  s->open = false;
  const uint64_t n = now - s->start;
  if (s->calls == 0 || n < s->min) s->min = n;
  if (s->calls == 0 || n > s->max) s->max = n;
  if (s->calls == s->cap) {
    const size_t cap = s->cap ? 2 * s->cap : 1024;
    uint64_t *all = realloc(s->all, cap * sizeof *all);
    if (all != NULL) {
      s->all = all;
      s->cap = cap;
    }
  }
  if (s->calls < s->cap) s->all[s->calls] = n;
  ++s->calls;
  s->total += n;
  if (g_print_calls) out("gust-insn-call id=%u n=%llu\n", (unsigned)(vaddr & (kIds - 1)), (unsigned long long)n);
}

/* Which marker (if any) a translated block is the entry of. */
static void *marker_role(const struct qemu_plugin_tb *tb) {
  const uint64_t pc = qemu_plugin_tb_vaddr(tb) & ~(uint64_t)1;
  if (g_have_addr) {
    if (pc == g_begin_addr) return &g_role_begin;
    if (pc == g_end_addr) return &g_role_end;
    return NULL;
  }
  const char *sym = qemu_plugin_insn_symbol(qemu_plugin_tb_get_insn(tb, 0));
  if (sym == NULL) return NULL;
  if (strcmp(sym, g_begin_sym) == 0) return &g_role_begin;
  if (strcmp(sym, g_end_sym) == 0) return &g_role_end;
  return NULL;
}

static void on_tb_exec(unsigned int vcpu, void *p) {
  (void)vcpu;
  const struct TbInfo *tb = p;
  if (g_stats[g_profile_id].open) tb->sym->insns += tb->n;
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  void *role = n > 0 ? marker_role(tb) : NULL;
  if (g_profile_id >= 0 && n > 0) {
    /* One small record per translation (a retranslated block gets a new one; never freed). */
    struct TbInfo *info = malloc(sizeof *info);
    if (info != NULL) {
      info->sym = sym_entry(qemu_plugin_insn_symbol(qemu_plugin_tb_get_insn(tb, 0)));
      info->n = n;
      qemu_plugin_register_vcpu_tb_exec_cb(tb, on_tb_exec, QEMU_PLUGIN_CB_NO_REGS, info);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
    qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_insns, 1);
    if (role != NULL)
      qemu_plugin_register_vcpu_mem_cb(insn, on_marker_store, QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_MEM_W, role);
  }
}

static int cmp_u64(const void *a, const void *b) {
  const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

static void on_exit_report(qemu_plugin_id_t id, void *p) {
  (void)id;
  (void)p;
  for (int i = 0; i < kIds; ++i) {
    struct IdStats *s = &g_stats[i];
    if (s->calls == 0 && s->unmatched == 0) continue;
    uint64_t median = 0, p99 = 0;
    if (s->calls > 0 && s->calls <= s->cap) { /* else an allocation failed: no quantiles */
      qsort(s->all, (size_t)s->calls, sizeof *s->all, cmp_u64);
      median = s->all[(s->calls - 1) / 2];
      p99 = s->all[(size_t)((double)(s->calls - 1) * 0.99)];
    }
    out("gust-insn id=%d calls=%llu mean=%.1f median=%llu p99=%llu min=%llu max=%llu total=%llu%s\n", i,
        (unsigned long long)s->calls, s->calls ? (double)s->total / (double)s->calls : 0.0,
        (unsigned long long)median, (unsigned long long)p99, (unsigned long long)s->min,
        (unsigned long long)s->max, (unsigned long long)s->total, s->unmatched ? " UNMATCHED-MARKERS" : "");
  }
  out("gust-insn all=%llu\n", (unsigned long long)g_insns);
  if (g_profile_id < 0) return;
  /* Largest first: selection over the (few hundred) used entries. */
  uint64_t sum = g_sym_unknown.insns + g_sym_overflow.insns;
  for (int i = 0; i < kSyms; ++i) sum += g_syms[i].insns;
  const uint64_t calls = g_stats[g_profile_id].calls ? g_stats[g_profile_id].calls : 1;
  out("gust-insn-profile id=%d insns=%llu per_call=%.1f\n", g_profile_id, (unsigned long long)sum,
      (double)sum / (double)calls);
  for (;;) {
    struct SymCount *best = NULL;
    for (int i = 0; i < kSyms; ++i)
      if (g_syms[i].insns > 0 && (best == NULL || g_syms[i].insns > best->insns)) best = &g_syms[i];
    if (best == NULL) break;
    out("gust-insn-profile %6.2f%% %12.1f %s\n", 100.0 * (double)best->insns / (double)(sum ? sum : 1),
        (double)best->insns / (double)calls, best->sym);
    best->insns = 0;
  }
  if (g_sym_unknown.insns)
    out("gust-insn-profile %6.2f%% %12.1f %s\n", 100.0 * (double)g_sym_unknown.insns / (double)(sum ? sum : 1),
        (double)g_sym_unknown.insns / (double)calls, g_sym_unknown.sym);
}

static bool parse_addr(const char *v, uint64_t *a) {
  char *end = NULL;
  *a = strtoull(v, &end, 0);
  return end != v && *end == '\0';
}

GUST_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv) {
  (void)info;
  bool have_begin = false, have_end = false;
  for (int i = 0; i < argc; ++i) {
    const char *a = argv[i];
    const char *eq = strchr(a, '=');
    if (eq == NULL) {
      fprintf(stderr, "insn_between_markers: argument without '=': %s\n", a);
      return -1;
    }
    const size_t k = (size_t)(eq - a);
    const char *v = eq + 1;
    if (k == 5 && strncmp(a, "begin", k) == 0) have_begin = parse_addr(v, &g_begin_addr);
    else if (k == 3 && strncmp(a, "end", k) == 0) have_end = parse_addr(v, &g_end_addr);
    else if (k == 9 && strncmp(a, "begin_sym", k) == 0) g_begin_sym = v;
    else if (k == 7 && strncmp(a, "end_sym", k) == 0) g_end_sym = v;
    else if (k == 7 && strncmp(a, "profile", k) == 0) {
      g_profile_id = atoi(v);
      if (g_profile_id < 0 || g_profile_id >= kIds) {
        fprintf(stderr, "insn_between_markers: profile=ID needs 0 <= ID < %d\n", kIds);
        return -1;
      }
    } else if (k == 5 && strncmp(a, "calls", k) == 0) g_print_calls = strcmp(v, "on") == 0 || strcmp(v, "true") == 0;
    else {
      fprintf(stderr, "insn_between_markers: unknown argument %s\n", a);
      return -1;
    }
  }
  if (have_begin != have_end) {
    fprintf(stderr, "insn_between_markers: give both begin= and end= (or neither)\n");
    return -1;
  }
  g_have_addr = have_begin;
  g_begin_addr &= ~(uint64_t)1;
  g_end_addr &= ~(uint64_t)1;
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_exit_report, NULL);
  return 0;
}
