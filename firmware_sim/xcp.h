/* XCP on CAN slave (ASAM MCD-1 XCP 1.x, CAN transport layer): calibration and measurement of the
 * virtual ECU by any XCP master (pyxcp, CANape, INCA) with the A2L file built from the parameter
 * table (`make a2l` -> build/gen/wetclutch.a2l).
 *
 * Packets: one CMD/STIM ID master -> slave, one RES/ERR/EV/DAQ ID slave -> master ([xcp] cmd_id,
 * res_id), at most 8 bytes (MAX_CTO = MAX_DTO = 8), Intel byte order, byte address granularity, no
 * block modes, no interleaved mode. Until CONNECT every packet is ignored (and counted), as the
 * standard asks; after it every command is answered with RES (0xFF ...) or ERR (0xFE code).
 *
 * Memory (addresses are segment-relative, so the A2L does not depend on where the process is loaded;
 * the address extension is always 0):
 *   XCP_CAL_BASE  + offset in xcp_cal_page_t  calibration segment 0, two pages:
 *                 page 0 = RAM working page, page 1 = reference page (the INI as loaded, read only).
 *                 Only the bytes of a table parameter are writable (not padding, not the table pointer).
 *   XCP_MEAS_BASE + offset in the measurement block given to xcp_init (the ECU's state: outputs and
 *                 counters; read only).
 *   XCP_TEXT_BASE the identification strings of GET_ID and the event names (read only; the master
 *                 reads them with UPLOAD after the command set the MTA).
 * A write (DOWNLOAD, SHORT_DOWNLOAD, COPY_CAL_PAGE) is made on a copy of the working page; each
 * parameter it touches is checked against its table range (wc_param_check), then the whole set
 * (wc_params_validate, wc_rig_params_validate); if the working page is the one the model uses, the
 * apply callback switches the model to the copy (between two steps). A refusal answers
 * ERR_OUT_OF_RANGE and leaves every page as it was.
 *
 * DAQ: dynamic (FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY in that order), absolute ODT numbers
 * as PID, a 4-byte timestamp (1 us per tick) in the first ODT of every sample (fixed), prescalers,
 * no STIM, no PID_OFF. Events: XCP_EVENT_STEP (every model step) and XCP_EVENT_10MS (every 10 ms of
 * model time). All ODTs of one sample are taken at the event, so a sample is consistent; a sample that
 * does not fit the queue is dropped whole and counted (daq_overloads).
 *
 * Seed and key (cfg.key != 0): CAL/PAG and DAQ are locked at every CONNECT. GET_SEED returns 4 bytes
 * s; the key is k = (s ^ key) * 0x9E3779B1 mod 2^32, then k ^= k >> 15, little-endian (xcp_key()).
 * A wrong key answers ERR_ACCESS_LOCKED and disconnects, as the standard asks.
 *
 * Static memory only; every loop is bounded by a compile-time maximum. */
#ifndef WETCLUTCH_ECU_XCP_H
#define WETCLUTCH_ECU_XCP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "wc_params.h"

/* The A2L's name: GET_ID type 1 answers it, `make a2l` writes build/gen/<name>.a2l. */
#define XCP_A2L_NAME "wetclutch"
/* GET_ID type 0 (ASCII identification). */
#define XCP_ID_TEXT "wetclutch-ecu virtual wet-clutch ECU"

#define XCP_MAX_CTO 8u
#define XCP_MAX_DTO 8u

#define XCP_CAL_BASE 0x00010000u
#define XCP_MEAS_BASE 0x00100000u
#define XCP_TEXT_BASE 0x00F00000u
/* Largest block of one BUILD_CHECKSUM (every segment is smaller). */
#define XCP_CHECKSUM_MAX 0x00010000u

/* Compile-time maxima of the DAQ pools and the transmit queue; [xcp] sets the limits in force. */
#define XCP_DAQ_LISTS_MAX 16
#define XCP_ODTS_MAX 64
#define XCP_ODT_ENTRIES_MAX 256
#define XCP_QUEUE_MAX 1024

/* Event channels: X(number, name, doc). */
#define XCP_EVENTS(X)                                                                                      \
    X(0, step, "every model step ([sim] dt_s)")                                                            \
    X(1, 10ms, "every 10 ms of model time")
#define XCP_EVENT_STEP 0u
#define XCP_EVENT_10MS 1u
#define XCP_EVENT_COUNT 2u
#define XCP_EVENT_10MS_NS 10000000ull

/* The calibration segment: the model's parameter set and the rig's, as laid out here. */
typedef struct {
    wc_params_t p;
    wc_rig_params_t rig;
} xcp_cal_page_t;

/* A packet of the transmit queue. */
typedef struct {
    uint8_t len;
    uint8_t data[XCP_MAX_DTO];
} xcp_packet_t;

typedef struct {
    uint32_t key;           /* seed-and-key secret; 0 = CAL/PAG and DAQ unprotected */
    uint16_t daq_lists;     /* 1..XCP_DAQ_LISTS_MAX */
    uint16_t odts;          /* 1..XCP_ODTS_MAX, in all lists together */
    uint16_t odt_entries;   /* 1..XCP_ODT_ENTRIES_MAX, in all ODTs together */
    uint16_t queue;         /* 1..XCP_QUEUE_MAX packets */
    uint64_t step_ns;       /* the model step, for GET_DAQ_EVENT_INFO */
} xcp_config_t;

/* Switches the model to *page between two steps; returns the library's status (a refusal names the
 * field in *bad). The page stays valid until the next successful call. */
typedef wc_status_t (*xcp_apply_fn)(void *ctx, const xcp_cal_page_t *page, wc_field_t *bad);

typedef struct {
    uint16_t odt_first, odt_count;
    uint8_t mode;           /* SET_DAQ_LIST_MODE bits kept (timestamp) */
    bool configured;        /* SET_DAQ_LIST_MODE seen */
    bool selected, running;
    uint16_t event;
    uint8_t prescaler, prescaler_count, priority;
} xcp_daq_list_t;

typedef struct {
    uint16_t entry_first, entry_count;
} xcp_odt_t;

typedef struct {
    uint32_t addr;
    uint8_t size;           /* 0 = not written yet */
} xcp_odt_entry_t;

/* Counters since init (saturating). Every packet given to xcp_command is in exactly one of
 * answered_ok, answered_err or ignored. */
typedef struct {
    uint32_t packets;       /* packets given to xcp_command */
    uint32_t answered_ok;   /* RES */
    uint32_t answered_err;  /* ERR (unknown command, bad length, out of range, ...) */
    uint32_t ignored;       /* no answer: not connected, or an empty packet */
    uint32_t refused_writes;/* calibration writes refused by a range or the validator */
    uint32_t queue_full;    /* responses dropped: the transmit queue was full */
    uint32_t daq_samples;   /* DAQ samples queued */
    uint32_t daq_overloads; /* DAQ samples dropped whole: no room in the queue */
} xcp_counters_t;

typedef struct {
    xcp_config_t cfg;
    const uint8_t *meas;
    size_t meas_len;
    xcp_apply_fn apply;
    void *apply_ctx;
    /* Calibration: the reference page, two working buffers (the current one is work[cur]). */
    xcp_cal_page_t ref;
    xcp_cal_page_t work[2];
    uint8_t cur;
    uint8_t ecu_page, xcp_page;  /* 0 = working, 1 = reference */
    /* Session. */
    bool connected;
    uint8_t locked;              /* resource bits still protected (0x01 CAL/PAG, 0x04 DAQ) */
    uint8_t seed_resource;       /* resource of the last GET_SEED, 0 = none pending */
    uint32_t seed;
    uint32_t rng;
    uint32_t mta;
    /* DAQ. */
    uint16_t n_daq, n_odt, n_entry;
    uint8_t alloc_stage;         /* 0 freed, 1 lists, 2 ODTs, 3 entries */
    uint16_t ptr_daq, ptr_odt, ptr_entry;
    bool ptr_valid;
    xcp_daq_list_t daq[XCP_DAQ_LISTS_MAX];
    xcp_odt_t odt[XCP_ODTS_MAX];
    xcp_odt_entry_t entry[XCP_ODT_ENTRIES_MAX];
    /* Transmit queue (responses and DTOs, in order). */
    xcp_packet_t q[XCP_QUEUE_MAX];
    uint16_t q_head, q_len;
    xcp_counters_t n;
} xcp_t;

/// Initialises the slave, disconnected. ref is the parameter set as loaded (copied into the reference
/// page and the working page); meas/meas_len the measurement segment (read at UPLOAD and at events,
/// must outlive x); apply (may be NULL: the pages are then only validated) switches the model. rng_seed
/// seeds the seed generator (any value). cfg limits are clamped into the compile-time maxima.
void xcp_init(xcp_t *x, const xcp_config_t *cfg, const xcp_cal_page_t *ref, const uint8_t *meas, size_t meas_len,
              xcp_apply_fn apply, void *apply_ctx, uint32_t rng_seed);

/// The command processor, a pure function of (state, packet): one packet from the master in, the
/// response out in res (returns its length, 1..8; 0 = no response). Any bytes, any length (a packet
/// longer than 8 bytes is answered ERR_CMD_SYNTAX). Bounded work (at most XCP_CHECKSUM_MAX bytes).
size_t xcp_command(xcp_t *x, const uint8_t *pkt, size_t len, uint8_t res[XCP_MAX_CTO]);

/// xcp_command with the response queued for transmission (a full queue drops it, counted).
void xcp_receive(xcp_t *x, const uint8_t *pkt, size_t len);

/// Event `event` happened at ts_us (the ECU's model time): samples every running DAQ list on it.
void xcp_event(xcp_t *x, unsigned event, uint32_t ts_us);

/// Mixes an unpredictable value (e.g. the time a command arrived) into the seed generator.
void xcp_stir(xcp_t *x, uint32_t v);

/// Takes the oldest queued packet into *p; false if the queue is empty.
bool xcp_pop(xcp_t *x, xcp_packet_t *p);

/// The page the model uses (the working page or the reference page).
const xcp_cal_page_t *xcp_ecu_page(const xcp_t *x);

/// The key for a seed and a secret (see the file comment).
uint32_t xcp_key(uint32_t seed, uint32_t secret);

/// True while at least one DAQ list runs.
bool xcp_daq_running(const xcp_t *x);

#endif
