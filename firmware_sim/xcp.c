#include "xcp.h"

#include <string.h>

/* Command codes and error codes of the standard (XCP 1.x protocol layer). */
enum {
    CMD_CONNECT = 0xFF,
    CMD_DISCONNECT = 0xFE,
    CMD_GET_STATUS = 0xFD,
    CMD_SYNCH = 0xFC,
    CMD_GET_COMM_MODE_INFO = 0xFB,
    CMD_GET_ID = 0xFA,
    CMD_GET_SEED = 0xF8,
    CMD_UNLOCK = 0xF7,
    CMD_SET_MTA = 0xF6,
    CMD_UPLOAD = 0xF5,
    CMD_SHORT_UPLOAD = 0xF4,
    CMD_BUILD_CHECKSUM = 0xF3,
    CMD_DOWNLOAD = 0xF0,
    CMD_SHORT_DOWNLOAD = 0xED,
    CMD_SET_CAL_PAGE = 0xEB,
    CMD_GET_CAL_PAGE = 0xEA,
    CMD_COPY_CAL_PAGE = 0xE4,
    CMD_SET_DAQ_PTR = 0xE2,
    CMD_WRITE_DAQ = 0xE1,
    CMD_SET_DAQ_LIST_MODE = 0xE0,
    CMD_START_STOP_DAQ_LIST = 0xDE,
    CMD_START_STOP_SYNCH = 0xDD,
    CMD_GET_DAQ_PROCESSOR_INFO = 0xDA,
    CMD_GET_DAQ_RESOLUTION_INFO = 0xD9,
    CMD_GET_DAQ_EVENT_INFO = 0xD7,
    CMD_FREE_DAQ = 0xD6,
    CMD_ALLOC_DAQ = 0xD5,
    CMD_ALLOC_ODT = 0xD4,
    CMD_ALLOC_ODT_ENTRY = 0xD3
};

enum {
    OK = -1, /* not an error code: answer RES */
    ERR_CMD_SYNCH = 0x00,
    ERR_CMD_UNKNOWN = 0x20,
    ERR_CMD_SYNTAX = 0x21,
    ERR_OUT_OF_RANGE = 0x22,
    ERR_WRITE_PROTECTED = 0x23,
    ERR_ACCESS_DENIED = 0x24,
    ERR_ACCESS_LOCKED = 0x25,
    ERR_PAGE_NOT_VALID = 0x26,
    ERR_MODE_NOT_VALID = 0x27,
    ERR_SEGMENT_NOT_VALID = 0x28,
    ERR_SEQUENCE = 0x29,
    ERR_DAQ_CONFIG = 0x2A,
    ERR_MEMORY_OVERFLOW = 0x30,
    ERR_GENERIC = 0x31,
    ERR_DAQ_ACTIVE = 0x11
};

#define PID_RES 0xFFu
#define PID_ERR 0xFEu
#define RES_CALPAG 0x01u
#define RES_DAQ 0x04u
#define TS_SIZE 4u
#define ENTRY_UNALLOCATED 0xFFFFu

/* The identification strings and event names, as the master reads them at XCP_TEXT_BASE. */
#define EV_NAME_(num, name, doc) #name,
typedef struct {
    char id[sizeof XCP_ID_TEXT];
    char a2l[sizeof XCP_A2L_NAME];
    char a2l_file[sizeof XCP_A2L_NAME ".a2l"];
    char event[XCP_EVENT_COUNT][8];
} text_t;
static const text_t text = {XCP_ID_TEXT, XCP_A2L_NAME, XCP_A2L_NAME ".a2l", {XCP_EVENTS(EV_NAME_)}};

/* The writable bytes of the calibration segment: every scalar row of the parameter table. */
typedef enum { K_REAL, K_INT, K_ENUM, K_TABLE } kind_t;
typedef struct {
    wc_field_t field;
    uint16_t off;
    uint8_t size;
    kind_t kind;
} cal_field_t;
#define CAL_MODEL_(sec, key, kind, ctype, unit, lo, hi, def, cond, ini, doc) \
    {WC_FIELD_##sec##_##key, (uint16_t)offsetof(xcp_cal_page_t, p.sec.key), (uint8_t)sizeof(ctype), K_##kind},
#define CAL_RIG_(sec, key, kind, ctype, unit, lo, hi, def, cond, ini, doc) \
    {WC_FIELD_##sec##_##key, (uint16_t)offsetof(xcp_cal_page_t, rig.key), (uint8_t)sizeof(ctype), K_##kind},
static const cal_field_t cal_fields[] = {WC_PARAMS_MODEL(CAL_MODEL_) WC_PARAMS_RIG(CAL_RIG_)};
#define N_CAL_FIELDS (sizeof cal_fields / sizeof cal_fields[0])
typedef char cal_page_fits_[(sizeof(xcp_cal_page_t) < XCP_MEAS_BASE - XCP_CAL_BASE) ? 1 : -1];
typedef char text_fits_[(sizeof(text_t) < 0x10000u) ? 1 : -1];

static void inc(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        ++*c;
    }
}

static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static void put16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static void put32(uint8_t *p, uint32_t v)
{
    put16(p, v);
    put16(p + 2, v >> 16);
}

uint32_t xcp_key(uint32_t seed, uint32_t secret)
{
    uint32_t k = (seed ^ secret) * 0x9E3779B1u;
    k ^= k >> 15;
    return k;
}

const xcp_cal_page_t *xcp_ecu_page(const xcp_t *x) { return x->ecu_page == 0u ? &x->work[x->cur] : &x->ref; }

static const xcp_cal_page_t *xcp_view_page(const xcp_t *x) { return x->xcp_page == 0u ? &x->work[x->cur] : &x->ref; }

/* n bytes at addr if they lie within one readable region (the calibration segment as seen through
 * `page`), else NULL. 64-bit sums: addr + n cannot wrap. */
static const uint8_t *readable(const xcp_t *x, uint32_t addr, uint32_t n, const xcp_cal_page_t *page, bool text_ok)
{
    const uint64_t a = addr, end = (uint64_t)addr + n;
    if (a >= XCP_CAL_BASE && end <= (uint64_t)XCP_CAL_BASE + sizeof(xcp_cal_page_t)) {
        return (const uint8_t *)page + (a - XCP_CAL_BASE);
    }
    if (a >= XCP_MEAS_BASE && end <= (uint64_t)XCP_MEAS_BASE + x->meas_len) {
        return x->meas + (a - XCP_MEAS_BASE);
    }
    if (text_ok && a >= XCP_TEXT_BASE && end <= (uint64_t)XCP_TEXT_BASE + sizeof(text_t)) {
        return (const uint8_t *)&text + (a - XCP_TEXT_BASE);
    }
    return NULL;
}

/* The rng of the seeds (xorshift32; any state but 0). */
static uint32_t next_seed(xcp_t *x)
{
    uint32_t s = x->rng;
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    x->rng = s;
    return s;
}

void xcp_stir(xcp_t *x, uint32_t v)
{
    const uint32_t r = x->rng ^ (v * 0x9E3779B1u);
    x->rng = r != 0u ? r : x->rng;
}

static void stop_all_daq(xcp_t *x)
{
    for (uint16_t i = 0; i < XCP_DAQ_LISTS_MAX; ++i) {
        x->daq[i].running = false;
        x->daq[i].selected = false;
    }
}

static void free_daq(xcp_t *x)
{
    memset(x->daq, 0, sizeof x->daq);
    x->n_daq = 0;
    x->n_odt = 0;
    x->n_entry = 0;
    x->alloc_stage = 0;
    x->ptr_valid = false;
}

void xcp_init(xcp_t *x, const xcp_config_t *cfg, const xcp_cal_page_t *ref, const uint8_t *meas, size_t meas_len,
              xcp_apply_fn apply, void *apply_ctx, uint32_t rng_seed)
{
    memset(x, 0, sizeof *x);
    x->cfg = *cfg;
#define CLAMP_(v, hi) ((v) < 1u ? 1u : (v) > (hi) ? (hi) : (v))
    x->cfg.daq_lists = (uint16_t)CLAMP_(cfg->daq_lists, (unsigned)XCP_DAQ_LISTS_MAX);
    x->cfg.odts = (uint16_t)CLAMP_(cfg->odts, (unsigned)XCP_ODTS_MAX);
    x->cfg.odt_entries = (uint16_t)CLAMP_(cfg->odt_entries, (unsigned)XCP_ODT_ENTRIES_MAX);
    x->cfg.queue = (uint16_t)CLAMP_(cfg->queue, (unsigned)XCP_QUEUE_MAX);
#undef CLAMP_
    x->meas = meas;
    x->meas_len = meas_len < (size_t)(XCP_TEXT_BASE - XCP_MEAS_BASE) ? meas_len : (size_t)(XCP_TEXT_BASE - XCP_MEAS_BASE);
    x->apply = apply;
    x->apply_ctx = apply_ctx;
    x->ref = *ref;
    x->work[0] = *ref;
    x->work[1] = *ref;
    x->rng = rng_seed != 0u ? rng_seed : 0x2545F491u;
    free_daq(x);
}

bool xcp_daq_running(const xcp_t *x)
{
    for (uint16_t i = 0; i < x->n_daq; ++i) {
        if (x->daq[i].running) {
            return true;
        }
    }
    return false;
}

static bool q_push(xcp_t *x, const uint8_t *data, size_t len)
{
    if (x->q_len >= x->cfg.queue) {
        return false;
    }
    xcp_packet_t *p = &x->q[(x->q_head + x->q_len) % x->cfg.queue];
    p->len = (uint8_t)len;
    memcpy(p->data, data, len);
    ++x->q_len;
    return true;
}

bool xcp_pop(xcp_t *x, xcp_packet_t *p)
{
    if (x->q_len == 0u) {
        return false;
    }
    *p = x->q[x->q_head];
    x->q_head = (uint16_t)((x->q_head + 1u) % x->cfg.queue);
    --x->q_len;
    return true;
}

/* ---- calibration ---- */

static const cal_field_t *field_at(uint32_t off)
{
    for (size_t i = 0; i < N_CAL_FIELDS; ++i) {
        if (off >= cal_fields[i].off && off < (uint32_t)cal_fields[i].off + cal_fields[i].size) {
            return &cal_fields[i];
        }
    }
    return NULL;
}

static wc_real_t field_value(const xcp_cal_page_t *page, const cal_field_t *f)
{
    const uint8_t *b = (const uint8_t *)page + f->off;
    if (f->kind == K_REAL) {
        wc_real_t v;
        memcpy(&v, b, sizeof v);
        return v;
    }
    int v;
    memcpy(&v, b, sizeof v);
    return (wc_real_t)v;
}

/* Makes *cand the working page: checked in full, and if the model uses the working page, switched
 * to by the model. Returns OK or the error code. */
static int commit_working(xcp_t *x, uint8_t cand)
{
    const xcp_cal_page_t *c = &x->work[cand];
    wc_field_t bad = WC_FIELD_NONE;
    wc_status_t st = wc_params_validate(&c->p, &bad);
    if (st == WC_OK) {
        st = wc_rig_params_validate(&c->rig, &c->p, &bad);
    }
    if (st == WC_OK && x->ecu_page == 0u && x->apply != NULL) {
        st = x->apply(x->apply_ctx, c, &bad);
    }
    if (st != WC_OK) {
        inc(&x->n.refused_writes);
        return ERR_OUT_OF_RANGE;
    }
    x->cur = cand;
    return OK;
}

static int cal_write(xcp_t *x, uint32_t addr, const uint8_t *data, uint32_t n)
{
    const uint64_t a = addr, end = (uint64_t)addr + n;
    if (!(a >= XCP_CAL_BASE && end <= (uint64_t)XCP_CAL_BASE + sizeof(xcp_cal_page_t))) {
        return readable(x, addr, n, xcp_view_page(x), true) != NULL ? ERR_WRITE_PROTECTED : ERR_ACCESS_DENIED;
    }
    if (x->xcp_page != 0u) {
        return ERR_WRITE_PROTECTED;   /* the reference page is the INI as loaded */
    }
    const uint32_t off = addr - XCP_CAL_BASE;
    const cal_field_t *touched[XCP_MAX_CTO];
    size_t n_touched = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const cal_field_t *f = field_at(off + i);
        if (f == NULL || f->kind == K_TABLE) {
            return ERR_WRITE_PROTECTED;   /* padding or the table pointer */
        }
        if (n_touched == 0u || touched[n_touched - 1u] != f) {
            touched[n_touched++] = f;
        }
    }
    const uint8_t cand = (uint8_t)(1u - x->cur);
    x->work[cand] = x->work[x->cur];
    memcpy((uint8_t *)&x->work[cand] + off, data, n);
    for (size_t i = 0; i < n_touched; ++i) {
        if (wc_param_check(touched[i]->field, field_value(&x->work[cand], touched[i])) != WC_OK) {
            inc(&x->n.refused_writes);
            return ERR_OUT_OF_RANGE;
        }
    }
    return commit_working(x, cand);
}

/* ---- commands ---- */

typedef struct {
    xcp_t *x;
    const uint8_t *c;   /* the command packet */
    size_t len;
    uint8_t *r;         /* the response */
    size_t rlen;
} ctx_t;

#define NEED(n)                    \
    do {                           \
        if (k->len < (size_t)(n)) { \
            return ERR_CMD_SYNTAX; \
        }                          \
    } while (0)

static int cmd_connect(ctx_t *k)
{
    NEED(2);
    xcp_t *x = k->x;
    if (k->c[1] > 1u) {
        return ERR_OUT_OF_RANGE;
    }
    if (!x->connected) {
        x->locked = x->cfg.key != 0u ? (uint8_t)(RES_CALPAG | RES_DAQ) : 0u;
        x->seed_resource = 0;
    }
    x->connected = true;
    k->r[1] = RES_CALPAG | RES_DAQ;
    k->r[2] = 0x80u; /* OPTIONAL (GET_COMM_MODE_INFO); Intel, byte granularity, no slave block mode */
    k->r[3] = XCP_MAX_CTO;
    put16(&k->r[4], XCP_MAX_DTO);
    k->r[6] = 1u; /* protocol layer version */
    k->r[7] = 1u; /* transport layer version */
    k->rlen = 8;
    return OK;
}

static int cmd_get_id(ctx_t *k)
{
    NEED(2);
    uint32_t off, n;
    switch (k->c[1]) {
    case 0: off = (uint32_t)offsetof(text_t, id); n = (uint32_t)strlen(text.id); break;
    case 1: off = (uint32_t)offsetof(text_t, a2l); n = (uint32_t)strlen(text.a2l); break;
    case 2: off = (uint32_t)offsetof(text_t, a2l_file); n = (uint32_t)strlen(text.a2l_file); break;
    default: return ERR_OUT_OF_RANGE;
    }
    k->x->mta = XCP_TEXT_BASE + off;
    k->r[1] = 0; /* the text is read by UPLOAD from the MTA */
    put32(&k->r[4], n);
    k->rlen = 8;
    return OK;
}

static int cmd_get_seed(ctx_t *k)
{
    NEED(3);
    xcp_t *x = k->x;
    if (k->c[1] == 1u) {
        return ERR_SEQUENCE;   /* a seed always fits one response: nothing remains */
    }
    if (k->c[1] != 0u || (k->c[2] != RES_CALPAG && k->c[2] != RES_DAQ)) {
        return ERR_OUT_OF_RANGE;
    }
    if ((x->locked & k->c[2]) == 0u) {
        k->r[1] = 0;   /* not protected */
        k->rlen = 2;
        return OK;
    }
    x->seed = next_seed(x);
    x->seed_resource = k->c[2];
    k->r[1] = 4;
    put32(&k->r[2], x->seed);
    k->rlen = 6;
    return OK;
}

static int cmd_unlock(ctx_t *k)
{
    NEED(2);
    xcp_t *x = k->x;
    if (x->seed_resource == 0u) {
        return ERR_SEQUENCE;
    }
    if (k->c[1] != 4u || k->len < 6u) {
        return ERR_CMD_SYNTAX;
    }
    const uint8_t res = x->seed_resource;
    x->seed_resource = 0;
    if (get32(&k->c[2]) != xcp_key(x->seed, x->cfg.key)) {
        x->connected = false;   /* a wrong key ends the session */
        stop_all_daq(x);
        return ERR_ACCESS_LOCKED;
    }
    x->locked = (uint8_t)(x->locked & ~res);
    k->r[1] = x->locked;
    k->rlen = 2;
    return OK;
}

static int upload_into(ctx_t *k, uint32_t addr, uint32_t n)
{
    if (n < 1u || n > XCP_MAX_CTO - 1u) {
        return ERR_OUT_OF_RANGE;
    }
    const uint8_t *src = readable(k->x, addr, n, xcp_view_page(k->x), true);
    if (src == NULL) {
        return ERR_ACCESS_DENIED;
    }
    memcpy(&k->r[1], src, n);
    k->rlen = 1u + n;
    k->x->mta = addr + n;
    return OK;
}

static uint32_t crc32_update(uint32_t crc, const uint8_t *p, uint32_t n)
{
    /* CRC-32 (IEEE 802.3, reflected 0xEDB88320): XCP_CRC_32. A nibble table keeps it small. */
    static const uint32_t t[16] = {0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
                                   0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
                                   0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
    for (uint32_t i = 0; i < n; ++i) {
        crc ^= p[i];
        crc = (crc >> 4) ^ t[crc & 0x0Fu];
        crc = (crc >> 4) ^ t[crc & 0x0Fu];
    }
    return crc;
}

static int cmd_build_checksum(ctx_t *k)
{
    NEED(8);
    xcp_t *x = k->x;
    const uint32_t n = get32(&k->c[4]);
    if (n < 1u || n > XCP_CHECKSUM_MAX) {
        return ERR_OUT_OF_RANGE;
    }
    const uint8_t *src = readable(x, x->mta, n, xcp_view_page(x), true);
    if (src == NULL) {
        return ERR_ACCESS_DENIED;
    }
    k->r[1] = 0x09u; /* XCP_CRC_32 */
    put32(&k->r[4], crc32_update(0xFFFFFFFFu, src, n) ^ 0xFFFFFFFFu);
    k->rlen = 8;
    x->mta += n;
    return OK;
}

static int cmd_download(ctx_t *k)
{
    NEED(2);
    const uint32_t n = k->c[1];
    if (n < 1u || n > XCP_MAX_CTO - 2u) {
        return ERR_OUT_OF_RANGE;
    }
    NEED(2u + n);
    const int rc = cal_write(k->x, k->x->mta, &k->c[2], n);
    if (rc == OK) {
        k->x->mta += n;
    }
    return rc;
}

static int cmd_short_download(ctx_t *k)
{
    NEED(8);
    const uint32_t n = k->c[1];
    NEED(8u + n);   /* with MAX_CTO 8 only n = 0 fits */
    if (k->c[3] != 0u) {
        return ERR_OUT_OF_RANGE;
    }
    const uint32_t addr = get32(&k->c[4]);
    if (n > 0u) {
        const int rc = cal_write(k->x, addr, &k->c[8], n);
        if (rc != OK) {
            return rc;
        }
    }
    k->x->mta = addr + n;
    return OK;
}

static int set_ecu_page(xcp_t *x, uint8_t page)
{
    if (page == x->ecu_page) {
        return OK;
    }
    const xcp_cal_page_t *p = page == 0u ? &x->work[x->cur] : &x->ref;
    wc_field_t bad = WC_FIELD_NONE;
    if (x->apply != NULL && x->apply(x->apply_ctx, p, &bad) != WC_OK) {
        return ERR_GENERIC;   /* both pages are validated sets: not expected */
    }
    x->ecu_page = page;
    return OK;
}

static int cmd_set_cal_page(ctx_t *k)
{
    NEED(4);
    const uint8_t mode = k->c[1];
    if ((mode & 0x03u) == 0u || (mode & 0x7Cu) != 0u) {
        return ERR_MODE_NOT_VALID;
    }
    if ((mode & 0x80u) == 0u && k->c[2] != 0u) {
        return ERR_SEGMENT_NOT_VALID;
    }
    if (k->c[3] > 1u) {
        return ERR_PAGE_NOT_VALID;
    }
    if ((mode & 0x01u) != 0u) {
        const int rc = set_ecu_page(k->x, k->c[3]);
        if (rc != OK) {
            return rc;
        }
    }
    if ((mode & 0x02u) != 0u) {
        k->x->xcp_page = k->c[3];
    }
    return OK;
}

static int cmd_get_cal_page(ctx_t *k)
{
    NEED(3);
    if (k->c[1] != 0x01u && k->c[1] != 0x02u) {
        return ERR_MODE_NOT_VALID;
    }
    if (k->c[2] != 0u) {
        return ERR_SEGMENT_NOT_VALID;
    }
    k->r[3] = k->c[1] == 0x01u ? k->x->ecu_page : k->x->xcp_page;
    k->rlen = 4;
    return OK;
}

static int cmd_copy_cal_page(ctx_t *k)
{
    NEED(5);
    xcp_t *x = k->x;
    if (k->c[1] != 0u || k->c[3] != 0u) {
        return ERR_SEGMENT_NOT_VALID;
    }
    if (k->c[2] > 1u || k->c[4] > 1u) {
        return ERR_PAGE_NOT_VALID;
    }
    if (k->c[2] == k->c[4]) {
        return OK;
    }
    if (k->c[4] == 1u) {
        return ERR_WRITE_PROTECTED;
    }
    const uint8_t cand = (uint8_t)(1u - x->cur);
    x->work[cand] = x->ref;
    return commit_working(x, cand);
}

/* ---- DAQ ---- */

static int daq_index(ctx_t *k, size_t at, uint16_t *d)
{
    *d = get16(&k->c[at]);
    return *d < k->x->n_daq ? OK : ERR_OUT_OF_RANGE;
}

static int cmd_alloc_daq(ctx_t *k)
{
    NEED(4);
    xcp_t *x = k->x;
    if (x->alloc_stage != 0u) {
        return ERR_SEQUENCE;
    }
    const uint16_t n = get16(&k->c[2]);
    if (n > x->cfg.daq_lists) {
        return ERR_MEMORY_OVERFLOW;
    }
    x->n_daq = n;
    x->alloc_stage = 1;
    return OK;
}

static int cmd_alloc_odt(ctx_t *k)
{
    NEED(5);
    xcp_t *x = k->x;
    if (x->alloc_stage != 1u && x->alloc_stage != 2u) {
        return ERR_SEQUENCE;
    }
    uint16_t d;
    if (daq_index(k, 2, &d) != OK || k->c[4] == 0u) {
        return ERR_OUT_OF_RANGE;
    }
    if (x->daq[d].odt_count != 0u) {
        return ERR_SEQUENCE;
    }
    const uint16_t n = k->c[4];
    if ((uint32_t)x->n_odt + n > x->cfg.odts) {
        return ERR_MEMORY_OVERFLOW;
    }
    x->daq[d].odt_first = x->n_odt;
    x->daq[d].odt_count = n;
    for (uint16_t i = 0; i < n; ++i) {
        x->odt[x->n_odt + i].entry_first = ENTRY_UNALLOCATED;
        x->odt[x->n_odt + i].entry_count = 0;
    }
    x->n_odt = (uint16_t)(x->n_odt + n);
    x->alloc_stage = 2;
    return OK;
}

static int cmd_alloc_odt_entry(ctx_t *k)
{
    NEED(6);
    xcp_t *x = k->x;
    if (x->alloc_stage != 2u && x->alloc_stage != 3u) {
        return ERR_SEQUENCE;
    }
    uint16_t d;
    if (daq_index(k, 2, &d) != OK || k->c[4] >= x->daq[d].odt_count) {
        return ERR_OUT_OF_RANGE;
    }
    xcp_odt_t *o = &x->odt[x->daq[d].odt_first + k->c[4]];
    if (o->entry_first != ENTRY_UNALLOCATED) {
        return ERR_SEQUENCE;
    }
    const uint16_t n = k->c[5];
    if ((uint32_t)x->n_entry + n > x->cfg.odt_entries) {
        return ERR_MEMORY_OVERFLOW;
    }
    o->entry_first = x->n_entry;
    o->entry_count = n;
    for (uint16_t i = 0; i < n; ++i) {
        x->entry[x->n_entry + i].size = 0;
        x->entry[x->n_entry + i].addr = 0;
    }
    x->n_entry = (uint16_t)(x->n_entry + n);
    x->alloc_stage = 3;
    return OK;
}

static int cmd_set_daq_ptr(ctx_t *k)
{
    NEED(6);
    xcp_t *x = k->x;
    uint16_t d;
    if (daq_index(k, 2, &d) != OK || k->c[4] >= x->daq[d].odt_count) {
        return ERR_OUT_OF_RANGE;
    }
    const xcp_odt_t *o = &x->odt[x->daq[d].odt_first + k->c[4]];
    if (o->entry_first == ENTRY_UNALLOCATED || k->c[5] >= o->entry_count) {
        return ERR_OUT_OF_RANGE;
    }
    if (x->daq[d].running) {
        return ERR_DAQ_ACTIVE;
    }
    x->ptr_daq = d;
    x->ptr_odt = k->c[4];
    x->ptr_entry = k->c[5];
    x->ptr_valid = true;
    return OK;
}

static int cmd_write_daq(ctx_t *k)
{
    NEED(8);
    xcp_t *x = k->x;
    if (!x->ptr_valid) {
        return ERR_SEQUENCE;
    }
    const xcp_daq_list_t *l = &x->daq[x->ptr_daq];
    const xcp_odt_t *o = &x->odt[l->odt_first + x->ptr_odt];
    if (x->ptr_entry >= o->entry_count) {
        return ERR_OUT_OF_RANGE;
    }
    if (l->running) {
        return ERR_DAQ_ACTIVE;
    }
    const uint8_t size = k->c[2];
    if (k->c[1] != 0xFFu || size < 1u || size > XCP_MAX_DTO - 1u || k->c[3] != 0u) {
        return ERR_OUT_OF_RANGE;
    }
    const uint32_t addr = get32(&k->c[4]);
    if (readable(x, addr, size, xcp_ecu_page(x), false) == NULL) {
        return ERR_ACCESS_DENIED;
    }
    xcp_odt_entry_t *e = &x->entry[o->entry_first + x->ptr_entry];
    e->addr = addr;
    e->size = size;
    ++x->ptr_entry;
    return OK;
}

static int cmd_set_daq_list_mode(ctx_t *k)
{
    NEED(8);
    xcp_t *x = k->x;
    uint16_t d;
    if (daq_index(k, 2, &d) != OK) {
        return ERR_OUT_OF_RANGE;
    }
    xcp_daq_list_t *l = &x->daq[d];
    if (l->running) {
        return ERR_DAQ_ACTIVE;
    }
    const uint8_t mode = k->c[1];
    const uint16_t ev = get16(&k->c[4]);
    /* alternating, STIM and PID_OFF are not supported */
    if ((mode & 0x23u) != 0u || ev >= XCP_EVENT_COUNT || k->c[6] == 0u) {
        return ERR_OUT_OF_RANGE;
    }
    l->mode = (uint8_t)(mode & 0x10u);
    l->event = ev;
    l->prescaler = k->c[6];
    l->priority = k->c[7];
    l->configured = true;
    return OK;
}

/* A list that can run: configured, with ODTs whose entries are all written and fit one DTO. */
static bool list_ok(const xcp_t *x, const xcp_daq_list_t *l)
{
    if (!l->configured || l->odt_count == 0u) {
        return false;
    }
    for (uint16_t j = 0; j < l->odt_count; ++j) {
        const xcp_odt_t *o = &x->odt[l->odt_first + j];
        uint32_t size = 1u + (j == 0u ? TS_SIZE : 0u);
        if (o->entry_first == ENTRY_UNALLOCATED) {
            return false;
        }
        for (uint16_t i = 0; i < o->entry_count; ++i) {
            const xcp_odt_entry_t *e = &x->entry[o->entry_first + i];
            if (e->size == 0u) {
                return false;
            }
            size += e->size;
        }
        if (size > XCP_MAX_DTO) {
            return false;
        }
    }
    return true;
}

static void arm(xcp_daq_list_t *l)
{
    l->running = true;
    l->prescaler_count = (uint8_t)(l->prescaler - 1u);   /* the first event after the start samples */
}

static int cmd_start_stop_daq_list(ctx_t *k)
{
    NEED(4);
    xcp_t *x = k->x;
    uint16_t d;
    if (k->c[1] > 2u || daq_index(k, 2, &d) != OK) {
        return ERR_OUT_OF_RANGE;
    }
    xcp_daq_list_t *l = &x->daq[d];
    if (k->c[1] == 0u) {
        l->running = false;
        l->selected = false;
    } else {
        if (!list_ok(x, l)) {
            return ERR_DAQ_CONFIG;
        }
        if (k->c[1] == 1u) {
            arm(l);
        } else {
            l->selected = true;
        }
    }
    k->r[1] = (uint8_t)l->odt_first;   /* absolute ODT numbers: the first PID */
    k->rlen = 2;
    return OK;
}

static int cmd_start_stop_synch(ctx_t *k)
{
    NEED(2);
    xcp_t *x = k->x;
    if (k->c[1] > 2u) {
        return ERR_OUT_OF_RANGE;
    }
    for (uint16_t i = 0; i < x->n_daq; ++i) {
        xcp_daq_list_t *l = &x->daq[i];
        if (k->c[1] == 0u) {
            l->running = false;
        } else if (l->selected) {
            if (k->c[1] == 1u) {
                arm(l);
            } else {
                l->running = false;
            }
        }
        l->selected = false;
    }
    return OK;
}

static int cmd_get_daq_event_info(ctx_t *k)
{
    NEED(4);
    xcp_t *x = k->x;
    const uint16_t ev = get16(&k->c[2]);
    if (ev >= XCP_EVENT_COUNT) {
        return ERR_OUT_OF_RANGE;
    }
    uint64_t ns = ev == XCP_EVENT_STEP ? x->cfg.step_ns : XCP_EVENT_10MS_NS;
    /* The largest unit (10^u ns, u = 0..9) that gives an exact cycle of at most 255. */
    uint8_t unit = 0, cycle = 0;
    uint64_t scale = 1000000000ull;
    for (int u = 9; u >= 0; --u, scale /= 10u) {
        if (ns % scale == 0u && ns / scale <= 255u && ns / scale > 0u) {
            unit = (uint8_t)u;
            cycle = (uint8_t)(ns / scale);
            break;
        }
    }
    k->r[1] = 0x84u; /* DAQ, consistency per event channel */
    k->r[2] = 0xFFu; /* any number of DAQ lists */
    k->r[3] = (uint8_t)strlen(text.event[ev]);
    k->r[4] = cycle;
    k->r[5] = unit;
    k->r[6] = (uint8_t)ev; /* priority */
    k->rlen = 7;
    x->mta = XCP_TEXT_BASE + (uint32_t)offsetof(text_t, event) + ev * (uint32_t)sizeof text.event[0];
    return OK;
}

static int locked(const ctx_t *k, uint8_t res) { return (k->x->locked & res) != 0u ? ERR_ACCESS_LOCKED : OK; }

static int dispatch(ctx_t *k)
{
    xcp_t *x = k->x;
    const uint8_t cmd = k->c[0];
    int rc;
    switch (cmd) {
    case CMD_CONNECT: return cmd_connect(k);
    case CMD_DISCONNECT:
        x->connected = false;
        stop_all_daq(x);
        return OK;
    case CMD_GET_STATUS:
        k->r[1] = xcp_daq_running(x) ? 0x40u : 0u;
        k->r[2] = x->locked;
        k->rlen = 6;
        return OK;
    case CMD_SYNCH: return ERR_CMD_SYNCH;
    case CMD_GET_COMM_MODE_INFO:
        k->r[7] = 0x10u; /* driver version 1.0 */
        k->rlen = 8;
        return OK;
    case CMD_GET_ID: return cmd_get_id(k);
    case CMD_GET_SEED: return cmd_get_seed(k);
    case CMD_UNLOCK: return cmd_unlock(k);
    case CMD_SET_MTA:
        NEED(8);
        if (k->c[3] != 0u) {
            return ERR_OUT_OF_RANGE;
        }
        x->mta = get32(&k->c[4]);
        return OK;
    case CMD_UPLOAD: NEED(2); return upload_into(k, x->mta, k->c[1]);
    case CMD_SHORT_UPLOAD:
        NEED(8);
        if (k->c[3] != 0u) {
            return ERR_OUT_OF_RANGE;
        }
        return upload_into(k, get32(&k->c[4]), k->c[1]);
    case CMD_BUILD_CHECKSUM: return cmd_build_checksum(k);
    default: break;
    }
    /* CAL/PAG */
    switch (cmd) {
    case CMD_DOWNLOAD: return (rc = locked(k, RES_CALPAG)) != OK ? rc : cmd_download(k);
    case CMD_SHORT_DOWNLOAD: return (rc = locked(k, RES_CALPAG)) != OK ? rc : cmd_short_download(k);
    case CMD_SET_CAL_PAGE: return (rc = locked(k, RES_CALPAG)) != OK ? rc : cmd_set_cal_page(k);
    case CMD_GET_CAL_PAGE: return (rc = locked(k, RES_CALPAG)) != OK ? rc : cmd_get_cal_page(k);
    case CMD_COPY_CAL_PAGE: return (rc = locked(k, RES_CALPAG)) != OK ? rc : cmd_copy_cal_page(k);
    default: break;
    }
    /* DAQ */
    switch (cmd) {
    case CMD_FREE_DAQ:
    case CMD_ALLOC_DAQ:
    case CMD_ALLOC_ODT:
    case CMD_ALLOC_ODT_ENTRY:
    case CMD_SET_DAQ_PTR:
    case CMD_WRITE_DAQ:
    case CMD_SET_DAQ_LIST_MODE:
    case CMD_START_STOP_DAQ_LIST:
    case CMD_START_STOP_SYNCH:
    case CMD_GET_DAQ_PROCESSOR_INFO:
    case CMD_GET_DAQ_RESOLUTION_INFO:
    case CMD_GET_DAQ_EVENT_INFO:
        if ((rc = locked(k, RES_DAQ)) != OK) {
            return rc;
        }
        break;
    default: return ERR_CMD_UNKNOWN;
    }
    switch (cmd) {
    case CMD_FREE_DAQ: free_daq(x); return OK;
    case CMD_ALLOC_DAQ: return cmd_alloc_daq(k);
    case CMD_ALLOC_ODT: return cmd_alloc_odt(k);
    case CMD_ALLOC_ODT_ENTRY: return cmd_alloc_odt_entry(k);
    case CMD_SET_DAQ_PTR: return cmd_set_daq_ptr(k);
    case CMD_WRITE_DAQ: return cmd_write_daq(k);
    case CMD_SET_DAQ_LIST_MODE: return cmd_set_daq_list_mode(k);
    case CMD_START_STOP_DAQ_LIST: return cmd_start_stop_daq_list(k);
    case CMD_START_STOP_SYNCH: return cmd_start_stop_synch(k);
    case CMD_GET_DAQ_PROCESSOR_INFO:
        k->r[1] = 0x13u; /* dynamic, prescaler, timestamps */
        put16(&k->r[2], x->cfg.daq_lists);
        put16(&k->r[4], XCP_EVENT_COUNT);
        k->r[6] = 0; /* MIN_DAQ: no predefined lists */
        k->r[7] = 0; /* absolute ODT numbers, address extension free, default optimisation */
        k->rlen = 8;
        return OK;
    case CMD_GET_DAQ_RESOLUTION_INFO:
        k->r[1] = 1;                     /* granularity of an ODT entry, DAQ */
        k->r[2] = XCP_MAX_DTO - 1u;      /* largest ODT entry, DAQ */
        k->r[3] = 1;
        k->r[4] = 0;                     /* no STIM */
        k->r[5] = 0x30u | 0x08u | 0x04u; /* 1 us, fixed, 4 bytes */
        put16(&k->r[6], 1u);             /* 1 tick per unit */
        k->rlen = 8;
        return OK;
    case CMD_GET_DAQ_EVENT_INFO: return cmd_get_daq_event_info(k);
    default: return ERR_CMD_UNKNOWN;
    }
}

size_t xcp_command(xcp_t *x, const uint8_t *pkt, size_t len, uint8_t res[XCP_MAX_CTO])
{
    inc(&x->n.packets);
    if (len == 0u || pkt == NULL || (!x->connected && pkt[0] != CMD_CONNECT)) {
        inc(&x->n.ignored);   /* no session (or nothing to read): the standard asks for silence */
        return 0;
    }
    memset(res, 0, XCP_MAX_CTO);
    ctx_t k = {x, pkt, len, res, 1};
    const int rc = len > XCP_MAX_CTO ? ERR_CMD_SYNTAX : dispatch(&k);
    if (rc == OK) {
        res[0] = PID_RES;
        inc(&x->n.answered_ok);
        return k.rlen;
    }
    res[0] = PID_ERR;
    res[1] = (uint8_t)rc;
    inc(&x->n.answered_err);
    return 2;
}

void xcp_receive(xcp_t *x, const uint8_t *pkt, size_t len)
{
    uint8_t res[XCP_MAX_CTO];
    const size_t n = xcp_command(x, pkt, len, res);
    if (n > 0u && !q_push(x, res, n)) {
        inc(&x->n.queue_full);
    }
}

void xcp_event(xcp_t *x, unsigned event, uint32_t ts_us)
{
    if (!x->connected) {
        return;
    }
    const xcp_cal_page_t *page = xcp_ecu_page(x);
    for (uint16_t d = 0; d < x->n_daq; ++d) {
        xcp_daq_list_t *l = &x->daq[d];
        if (!l->running || l->event != event) {
            continue;
        }
        if (++l->prescaler_count < l->prescaler) {
            continue;
        }
        l->prescaler_count = 0;
        if ((uint32_t)x->cfg.queue - x->q_len < l->odt_count) {
            inc(&x->n.daq_overloads);   /* the whole sample or nothing */
            continue;
        }
        for (uint16_t j = 0; j < l->odt_count; ++j) {
            const xcp_odt_t *o = &x->odt[l->odt_first + j];
            uint8_t dto[XCP_MAX_DTO];
            size_t n = 0;
            dto[n++] = (uint8_t)(l->odt_first + j);
            if (j == 0u) {
                put32(&dto[n], ts_us);
                n += TS_SIZE;
            }
            for (uint16_t i = 0; i < o->entry_count; ++i) {
                const xcp_odt_entry_t *e = &x->entry[o->entry_first + i];
                const uint8_t *src = readable(x, e->addr, e->size, page, false);
                if (src != NULL && n + e->size <= XCP_MAX_DTO) {   /* both checked at WRITE_DAQ/start */
                    memcpy(&dto[n], src, e->size);
                }
                n += e->size;
            }
            (void)q_push(x, dto, n > XCP_MAX_DTO ? XCP_MAX_DTO : n);
        }
        inc(&x->n.daq_samples);
    }
}
