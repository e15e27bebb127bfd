#define _DEFAULT_SOURCE
#include "offline.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

#include "profile.h"
#include "rig.h"

/* Fixed-point formatting: much faster than printf and byte-for-byte deterministic. */
static char *put_u64(char *p, uint64_t v)
{
    char tmp[24];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u);
    while (n > 0) {
        *p++ = tmp[--n];
    }
    return p;
}

static const double pow10_tab[10] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};

static char *put_fixed(char *p, double v, int decimals)
{
    if (!isfinite(v)) {
        p[0] = 'n';   /* not reached with the library's finite outputs; kept parseable */
        p[1] = 'a';
        p[2] = 'n';
        return p + 3;
    }
    const double scale = pow10_tab[decimals];
    double a = fabs(v) * scale + 0.5;
    if (a >= 9.0e18) {   /* beyond the integer path: rare, so printf is fine */
        return p + sprintf(p, "%.*f", decimals, v);
    }
    const uint64_t q = (uint64_t)a;
    if (v < 0.0 && q != 0u) {
        *p++ = '-';
    }
    const uint64_t ip = q / (uint64_t)scale;
    uint64_t fp = q % (uint64_t)scale;
    p = put_u64(p, ip);
    if (decimals > 0) {
        *p++ = '.';
        for (int i = decimals - 1; i >= 0; --i) {
            p[i] = (char)('0' + (int)(fp % 10u));
            fp /= 10u;
        }
        p += decimals;
    }
    return p;
}

/* The trace's columns, described once: X(name, value, decimals), the value an expression of t_s, cmd_kPa
 * and the step's outputs o. The first columns keep their historic order; new ones go at the end. */
#define TRACE_COLUMNS(X)                                                                                   \
    X(t_s, t_s, 6)                                                                                         \
    X(pressure_kPa, o->pressure_kPa, 3)                                                                    \
    X(force_N, o->force_N, 3)                                                                              \
    X(state, (int)o->state, 0)                                                                             \
    X(speed_in_rpm, o->speed_in_rpm, 4)                                                                    \
    X(speed_out_rpm, o->speed_out_rpm, 4)                                                                  \
    X(slip_rpm, o->slip_rpm, 4)                                                                            \
    X(mu, o->mu, 6)                                                                                        \
    X(torque_Nm, o->torque_Nm, 4)                                                                          \
    X(heat_W, o->heat_W, 3)                                                                                \
    X(energy_J, o->energy_total_J, 4)                                                                      \
    X(temp_C, o->temp_C, 5)                                                                                \
    X(temp_max_C, o->temp_max_C, 5)                                                                        \
    X(pressure_cmd_kPa, cmd_kPa, 3)                                                                        \
    X(regime, (int)o->regime, 0)                                                                           \
    X(energy_engagement_J, o->energy_engagement_J, 4)                                                      \
    X(oil_temp_C, o->oil_temp_C, 3)                                                                        \
    X(pressure_eff_kPa, o->pressure_eff_kPa, 3)                                                            \
    X(stroke_fraction, o->stroke_fraction, 6)                                                              \
    X(friction_torque_Nm, o->friction_torque_Nm, 4)                                                        \
    X(drag_torque_Nm, o->drag_torque_Nm, 5)                                                                \
    X(film_fraction, o->film_fraction, 5)                                                                  \
    X(capacity_Nm, o->capacity_Nm, 4)                                                                      \
    X(temp_surface_C, o->temp_surface_C, 5)                                                                \
    X(temp_core_C, o->temp_core_C, 5)                                                                      \
    X(oil_out_C, o->oil_out_C, 5)                                                                          \
    X(heat_to_oil_W, o->heat_to_oil_W, 3)

#define TRACE_NAME_(name, value, decimals) "," #name
/* (the leading comma of the first name is skipped) */
static const char *const trace_header = &(TRACE_COLUMNS(TRACE_NAME_) "\n")[1];
#undef TRACE_NAME_

static size_t format_row(char *buf, double t_s, double cmd_kPa, const wc_out_t *o)
{
    char *p = buf;
#define TRACE_VALUE_(name, value, decimals)                                                                \
    p = put_fixed(p, (double)(value), decimals);                                                           \
    *p++ = ',';
    TRACE_COLUMNS(TRACE_VALUE_)
#undef TRACE_VALUE_
    p[-1] = '\n';   /* the last separator ends the row */
    return (size_t)(p - buf);
}

static void apply_row(ecu_rig_t *rig, const ecu_profile_t *pr, const ecu_profile_row_t *r, wc_real_t *cmd_kPa)
{
    *cmd_kPa = (wc_real_t)r->v[ECU_PCOL_PRESSURE_KPA];
    if (pr->has[ECU_PCOL_SPEED_IN_RPM]) {
        rig->profile_in = true;
        rig->profile_in_rpm = (wc_real_t)r->v[ECU_PCOL_SPEED_IN_RPM];
    }
    if (pr->has[ECU_PCOL_SPEED_OUT_RPM]) {
        rig->profile_out = true;
        rig->profile_out_rpm = (wc_real_t)r->v[ECU_PCOL_SPEED_OUT_RPM];
    }
    if (pr->has[ECU_PCOL_DRIVE_TORQUE_NM]) {
        rig->drive_torque_Nm = (wc_real_t)r->v[ECU_PCOL_DRIVE_TORQUE_NM];
    }
    if (pr->has[ECU_PCOL_LOAD_TORQUE_NM]) {
        rig->load_torque_Nm = (wc_real_t)r->v[ECU_PCOL_LOAD_TORQUE_NM];
    }
    if (pr->has[ECU_PCOL_OIL_TEMP_C]) {
        rig->oil_temp_C = (wc_real_t)r->v[ECU_PCOL_OIL_TEMP_C];
    }
}

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}


/* ---- the trace file ---- */

typedef struct {
    FILE *f;
    char *path;   /* where the trace ends up (out, or the target of a symbolic link out names) */
    char *tmp;    /* the temporary file renamed onto path at the end; NULL: written directly */
} trace_t;

enum { TRACE_OK = 0, TRACE_ERROR = -1, TRACE_INTERRUPTED = -2 };

static const char *file_kind(mode_t m)
{
    return S_ISDIR(m) ? "a directory" : S_ISBLK(m) ? "a block device" : S_ISSOCK(m) ? "a socket" : "not a file";
}

/* Opens the trace as offline.h describes. Errors are reported; an open interrupted by a signal
 * (a FIFO without a reader blocks in open) is not. */
static int trace_open(trace_t *t, const char *out, FILE *err)
{
    memset(t, 0, sizeof *t);
    struct stat st;
    bool exists = lstat(out, &st) == 0;
    if (exists && S_ISLNK(st.st_mode)) {
        t->path = realpath(out, NULL);
        if (t->path == NULL || stat(t->path, &st) != 0) {
            fprintf(err, "%s: a symbolic link to nothing usable: %s\n", out, strerror(errno));
            free(t->path);
            t->path = NULL;
            return TRACE_ERROR;
        }
    } else {
        t->path = strdup(out);
        if (t->path == NULL) {
            fprintf(err, "wetclutch-ecu: out of memory\n");
            return TRACE_ERROR;
        }
    }
    if (exists && S_ISDIR(st.st_mode)) {
        fprintf(err, "%s: is a directory\n", out);
        return TRACE_ERROR;
    }
    if (exists && (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode))) {
        const int fd = open(t->path, O_WRONLY | O_NOCTTY | O_CLOEXEC);
        if (fd < 0) {
            if (errno == EINTR) {
                return TRACE_INTERRUPTED;
            }
            fprintf(err, "%s: cannot open for writing: %s\n", out, strerror(errno));
            return TRACE_ERROR;
        }
        t->f = fdopen(fd, "w");
        if (t->f == NULL) {
            fprintf(err, "%s: cannot open for writing: %s\n", out, strerror(errno));
            close(fd);
            return TRACE_ERROR;
        }
        return TRACE_OK;
    }
    if (exists && !S_ISREG(st.st_mode)) {
        fprintf(err, "%s: is %s; the trace goes to a regular file, a FIFO or a character device\n", out,
                file_kind(st.st_mode));
        return TRACE_ERROR;
    }
    /* A new path or a regular file: a temporary file beside it, renamed when complete. */
    const size_t plen = strlen(t->path);
    t->tmp = malloc(plen + 16u);
    if (t->tmp == NULL) {
        fprintf(err, "wetclutch-ecu: out of memory\n");
        return TRACE_ERROR;
    }
    memcpy(t->tmp, t->path, plen);
    memcpy(t->tmp + plen, ".tmp.XXXXXX", 12);
    const int fd = mkstemp(t->tmp);
    if (fd >= 0) {
        const mode_t um = umask(0);   /* mkstemp makes 0600; give the trace the usual 0666 & ~umask */
        umask(um);
        (void)fchmod(fd, (mode_t)(0666 & ~um));
    }
    t->f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (t->f == NULL) {
        fprintf(err, "%s: cannot create the trace: %s\n", out, strerror(errno));
        if (fd >= 0) {
            close(fd);
            unlink(t->tmp);
        }
        free(t->tmp);
        t->tmp = NULL;
        return TRACE_ERROR;
    }
    return TRACE_OK;
}

/* Closes the trace; complete: flushed and (temporary file) renamed into place, else the
 * temporary file is removed. Returns TRACE_OK or TRACE_ERROR (reported). */
static int trace_close(trace_t *t, bool complete, FILE *err)
{
    int rc = TRACE_OK;
    const char *shown = t->tmp != NULL ? t->tmp : t->path;
    if (t->f != NULL) {
        if (complete && (fflush(t->f) != 0 || ferror(t->f))) {
            fprintf(err, "%s: write error: %s\n", shown, strerror(errno));
            rc = TRACE_ERROR;
        }
        if (fclose(t->f) != 0 && complete && rc == TRACE_OK) {
            fprintf(err, "%s: write error: %s\n", shown, strerror(errno));
            rc = TRACE_ERROR;
        }
        t->f = NULL;
    }
    if (t->tmp != NULL) {
        if (complete && rc == TRACE_OK && rename(t->tmp, t->path) != 0) {
            fprintf(err, "%s: cannot rename %s to it: %s\n", t->path, t->tmp, strerror(errno));
            rc = TRACE_ERROR;
        }
        if (!complete || rc != TRACE_OK) {
            unlink(t->tmp);
        }
    }
    free(t->tmp);
    free(t->path);
    t->tmp = NULL;
    t->path = NULL;
    return rc;
}

/* ---- the run ---- */

static bool stopped(const ecu_offline_opts_t *o) { return o->stop != NULL && *o->stop != 0; }

/* The step count of the run into *n; false after reporting a run longer than the bound. */
static bool run_steps(const ecu_offline_opts_t *opts, const ecu_profile_t *pr, double dt, uint64_t *n, FILE *err)
{
    const double end_s =
        opts->duration_s > 0.0 ? opts->duration_s : pr->rows[pr->n - 1u].v[ECU_PCOL_T_S];
    const uint64_t max_steps = opts->max_steps > 0u ? opts->max_steps : ECU_OFFLINE_MAX_STEPS;
    const double steps = round(end_s / dt);   /* a double here: it may exceed 2^64 */
    if (!(steps <= (double)max_steps)) {
        fprintf(err,
                "wetclutch-ecu: the run is %.0f steps (%g s at dt %g s), more than --max-steps %llu; "
                "give --max-steps N for a longer run, or --duration S for a shorter one\n",
                steps, end_s, dt, (unsigned long long)max_steps);
        return false;
    }
    *n = (uint64_t)steps;
    return true;
}

int ecu_offline_run(const ecu_config_t *cfg, const ecu_offline_opts_t *opts, ecu_offline_result_t *res,
                    FILE *err)
{
    memset(res, 0, sizeof *res);
    const double t_start = mono_s();
    ecu_profile_t pr;
    if (ecu_profile_load(opts->profile_path, &pr, err) != 0) {
        return ECU_OFFLINE_INPUT;
    }
    const double dt = (double)cfg->sim.dt_s;
    uint64_t n_steps = 0;
    if (!run_steps(opts, &pr, dt, &n_steps, err)) {
        ecu_profile_free(&pr);
        return ECU_OFFLINE_TOO_LONG;
    }
    const uint32_t every = opts->every > 0u ? opts->every : 1u;

    ecu_rig_t *rig = malloc(sizeof *rig);
    if (rig == NULL) {
        fprintf(err, "wetclutch-ecu: out of memory\n");
        ecu_profile_free(&pr);
        return ECU_OFFLINE_IO;
    }
    wc_field_t bad = WC_FIELD_NONE;
    const wc_status_t st = ecu_rig_init(rig, cfg, &bad);
    if (st != WC_OK) {
        fprintf(err, "%s: %s: %s\n", cfg->path, wc_field_name(bad), wc_status_str(st));
        free(rig);
        ecu_profile_free(&pr);
        return ECU_OFFLINE_INPUT;
    }

    trace_t trace;
    const int to = trace_open(&trace, opts->out_path, err);
    if (to != TRACE_OK) {
        (void)trace_close(&trace, false, err);
        free(rig);
        ecu_profile_free(&pr);
        return to == TRACE_INTERRUPTED || stopped(opts) ? ECU_OFFLINE_INTERRUPTED : ECU_OFFLINE_IO;
    }
    FILE *out = trace.f;
    static char iobuf[1u << 20];
    setvbuf(out, iobuf, _IOFBF, sizeof iobuf);
    fputs(trace_header, out);

    wc_out_t o;
    ecu_rig_initial_out(rig, &o);

    size_t next_row = 0;
    wc_real_t cmd_kPa = WC_R(0.0);
    /* Rows that apply at t = 0. */
    while (next_row < pr.n && pr.rows[next_row].v[ECU_PCOL_T_S] <= 1e-9 * dt) {
        apply_row(rig, &pr, &pr.rows[next_row], &cmd_kPa);
        ++next_row;
    }
    char line[512];
    size_t len = format_row(line, 0.0, (double)cmd_kPa, &o);
    fwrite(line, 1, len, out);
    res->rows = 1;
    uint32_t until_row = every;
    for (uint64_t k = 1; k <= n_steps && !stopped(opts); ++k) {
        /* Inputs held over the step from t_{k-1}; rows at t <= t_{k-1} apply. */
        const double t_prev = (double)(k - 1u) * dt;
        while (next_row < pr.n && pr.rows[next_row].v[ECU_PCOL_T_S] <= t_prev + 1e-9 * dt) {
            apply_row(rig, &pr, &pr.rows[next_row], &cmd_kPa);
            ++next_row;
        }
        const double cmd_used = (double)cmd_kPa;
        if (ecu_rig_step(rig, cmd_kPa, &o) != WC_OK && res->model_faults < UINT32_MAX) {
            ++res->model_faults;
        }
        if (--until_row == 0u || k == n_steps) {
            until_row = every;
            len = format_row(line, (double)k * dt, cmd_used, &o);
            fwrite(line, 1, len, out);
            ++res->rows;
        }
        res->steps = k;
    }
    const bool interrupted = stopped(opts);
    const int tc = trace_close(&trace, !interrupted, err);
    free(rig);
    ecu_profile_free(&pr);
    res->wall_s = mono_s() - t_start;
    if (interrupted) {
        return ECU_OFFLINE_INTERRUPTED;
    }
    return tc == TRACE_OK ? ECU_OFFLINE_OK : ECU_OFFLINE_IO;
}
