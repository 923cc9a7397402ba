/*
 * insncount: a QEMU 7.2 TCG plugin that counts executed guest instructions per address
 * between two marker functions of the benchmark firmware.
 *
 *   qemu-system-arm ... -plugin ./libinsncount.so,begin=0x..,end=0x..,flush=0x..,out=FILE
 *
 * `begin`, `end`, `flush` are the (Thumb-bit-cleared) addresses of the firmware's
 * `rfr_bench_begin`, `rfr_bench_end` and `rfr_bench_flush`. Every execution of a
 * translation block (TB) is counted, per instruction address, while a region is open:
 * from the first instruction of `rfr_bench_begin` (included) up to the first instruction
 * of `rfr_bench_end` (excluded). Each region closing writes one line `r <instructions>`;
 * `rfr_bench_flush` writes the per-address counts summed over the regions since the last
 * flush, and clears them:
 *
 *   flush <k>
 *   <addr hex> <executions> <taken>
 *   ...
 *   end <k>
 *
 * `taken` counts, for the last instruction of a TB, how often the next executed TB did
 * not start at the fall-through address (a taken branch); it is 0 for other addresses.
 * Exceptions inside a TB (none occur in the benchmarks) would over-count that TB.
 *
 * QEMU 7.2 installs no plugin header (Debian's qemu-system-arm has plugin support but no
 * -dev package), so the few entry points used here are declared below from QEMU's
 * documented plugin API (docs/devel/tcg-plugins.rst, API version 1). Build:
 *   cc -O2 -shared -fPIC -o libinsncount.so insncount.c
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- QEMU plugin API (version 1), declarations only ---- */
typedef uint64_t qemu_plugin_id_t;
typedef struct {
    const char *target_name;
    struct { int min; int cur; } version;
    bool system_emulation;
    union { struct { int smp_vcpus; int max_vcpus; } system; };
} qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb *tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
size_t qemu_plugin_insn_size(const struct qemu_plugin_insn *insn);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))
QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;
/* ---- end of API declarations ---- */

/* Code lives in flash; 0x0000_0000 aliases it at boot. Halfword-aligned slots. */
#define FLASH_BASE 0x08000000u
#define FLASH_SIZE (1u << 20)
#define SLOTS (FLASH_SIZE / 2)

typedef struct {
    uint32_t start;       /* address of the first instruction */
    uint32_t fallthrough; /* address after the last instruction */
    uint32_t last;        /* address of the last instruction */
    uint32_t n;           /* instructions */
    uint32_t slot[];      /* slot of each instruction (UINT32_MAX: outside flash) */
} tb_info;

static uint64_t *execs, *taken;
static uint8_t *touched;
static uint32_t *touched_list;
static size_t n_touched;
static uint64_t begin_addr, end_addr, flush_addr;
static uint64_t region_total; /* instructions of the open region */
static FILE *out;
static bool open_region;
static unsigned region;
static const tb_info *prev;
static uint64_t outside; /* executions outside flash while a region was open */

static uint32_t slot_of(uint64_t a)
{
    if (a >= FLASH_BASE && a < FLASH_BASE + FLASH_SIZE) {
        return (uint32_t)((a - FLASH_BASE) / 2);
    }
    if (a < FLASH_SIZE) {
        return (uint32_t)(a / 2);
    }
    return UINT32_MAX;
}

static void touch(uint32_t s)
{
    if (!touched[s]) {
        touched[s] = 1;
        touched_list[n_touched++] = s;
    }
}

static void close_region(void)
{
    fprintf(out, "r %llu\n", (unsigned long long)region_total);
    region_total = 0;
}

static void flush(void)
{
    fprintf(out, "flush %u\n", region);
    for (size_t i = 0; i < n_touched; i++) {
        uint32_t s = touched_list[i];
        if (execs[s]) {
            fprintf(out, "%08x %llu %llu\n", FLASH_BASE + 2 * s, (unsigned long long)execs[s],
                    (unsigned long long)taken[s]);
        }
        execs[s] = 0;
        taken[s] = 0;
        touched[s] = 0;
    }
    n_touched = 0;
    fprintf(out, "outside %llu\nend %u\n", (unsigned long long)outside, region);
    fflush(out);
    outside = 0;
    region++;
}

static void tb_exec(unsigned int vcpu, void *udata)
{
    const tb_info *t = udata;
    (void)vcpu;
    if (t->start == flush_addr && !open_region) {
        flush();
        return;
    }
    if (t->start == begin_addr && !open_region) {
        open_region = true;
        prev = NULL;
    } else if (t->start == end_addr && open_region) {
        if (prev && prev->fallthrough != t->start && prev->slot[prev->n - 1] != UINT32_MAX) {
            taken[prev->slot[prev->n - 1]]++;
        }
        open_region = false;
        close_region();
        return;
    }
    if (!open_region) {
        return;
    }
    if (prev && prev->fallthrough != t->start && prev->slot[prev->n - 1] != UINT32_MAX) {
        taken[prev->slot[prev->n - 1]]++;
    }
    for (uint32_t i = 0; i < t->n; i++) {
        uint32_t s = t->slot[i];
        if (s == UINT32_MAX) {
            outside++;
            region_total++;
            continue;
        }
        touch(s);
        execs[s]++;
        region_total++;
    }
    prev = t;
}

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    if (n == 0) {
        return;
    }
    /* One record per translation; QEMU may retranslate a block, which only costs memory. */
    tb_info *t = malloc(sizeof(tb_info) + n * sizeof(uint32_t));
    if (!t) {
        return;
    }
    t->n = (uint32_t)n;
    t->start = (uint32_t)qemu_plugin_tb_vaddr(tb);
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t a = qemu_plugin_insn_vaddr(insn);
        t->slot[i] = slot_of(a);
        if (i == n - 1) {
            t->last = (uint32_t)a;
            t->fallthrough = (uint32_t)(a + qemu_plugin_insn_size(insn));
        }
    }
    qemu_plugin_register_vcpu_tb_exec_cb(tb, tb_exec, QEMU_PLUGIN_CB_NO_REGS, t);
}

static void at_exit(qemu_plugin_id_t id, void *p)
{
    (void)id;
    (void)p;
    if (out) {
        fprintf(out, "exit %u regions\n", region);
        fclose(out);
        out = NULL;
    }
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc,
                                           char **argv)
{
    const char *path = NULL;
    (void)info;
    for (int i = 0; i < argc; i++) {
        if (strncmp(argv[i], "begin=", 6) == 0) {
            begin_addr = strtoull(argv[i] + 6, NULL, 0) & ~1ull;
        } else if (strncmp(argv[i], "end=", 4) == 0) {
            end_addr = strtoull(argv[i] + 4, NULL, 0) & ~1ull;
        } else if (strncmp(argv[i], "flush=", 6) == 0) {
            flush_addr = strtoull(argv[i] + 6, NULL, 0) & ~1ull;
        } else if (strncmp(argv[i], "out=", 4) == 0) {
            path = argv[i] + 4;
        }
    }
    if (!begin_addr || !end_addr || !flush_addr || !path) {
        fprintf(stderr, "insncount: need begin=, end=, flush= and out=\n");
        return -1;
    }
    out = fopen(path, "w");
    execs = calloc(SLOTS, sizeof(uint64_t));
    taken = calloc(SLOTS, sizeof(uint64_t));
    touched = calloc(SLOTS, 1);
    touched_list = calloc(SLOTS, sizeof(uint32_t));
    if (!out || !execs || !taken || !touched || !touched_list) {
        fprintf(stderr, "insncount: cannot open %s or allocate\n", path);
        return -1;
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
