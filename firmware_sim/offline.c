#define _DEFAULT_SOURCE
#include "offline.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

#include "rig.h"
#include "wcf_meta.h"

enum { C_T, C_P, C_NIN, C_NOUT, C_TDRIVE, C_TLOAD, C_OIL, C_COUNT };

static const char *const col_names[C_COUNT] = {"t_s", "pressure_kPa", "speed_in_rpm", "speed_out_rpm",
                                               "drive_torque_Nm", "load_torque_Nm", "oil_temp_C"};
/* Ranges of the matching DBC command signals (t_s: any non-negative time). */
static const double col_min[C_COUNT] = {0.0,
                                        (double)WCF_META_PRESSURE_CMD_PRESSURE_K_PA_MIN,
                                        (double)WCF_META_RIG_CMD_RIG_SPEED_IN_RPM_MIN,
                                        (double)WCF_META_RIG_CMD_RIG_SPEED_OUT_RPM_MIN,
                                        (double)WCF_META_RIG_LOAD_CMD_DRIVE_TORQUE_NM_MIN,
                                        (double)WCF_META_RIG_LOAD_CMD_LOAD_TORQUE_NM_MIN,
                                        (double)WCF_META_RIG_LOAD_CMD_OIL_TEMP_CMD_C_MIN};
static const double col_max[C_COUNT] = {1e7,
                                        (double)WCF_META_PRESSURE_CMD_PRESSURE_K_PA_MAX,
                                        (double)WCF_META_RIG_CMD_RIG_SPEED_IN_RPM_MAX,
                                        (double)WCF_META_RIG_CMD_RIG_SPEED_OUT_RPM_MAX,
                                        (double)WCF_META_RIG_LOAD_CMD_DRIVE_TORQUE_NM_MAX,
                                        (double)WCF_META_RIG_LOAD_CMD_LOAD_TORQUE_NM_MAX,
                                        (double)WCF_META_RIG_LOAD_CMD_OIL_TEMP_CMD_C_MAX};

typedef struct {
    double v[C_COUNT];
} row_t;

typedef struct {
    row_t *rows;
    size_t n, cap;
    bool has[C_COUNT];
} profile_t;

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') {
        ++s;
    }
    char *z = s + strlen(s);
    while (z > s && (z[-1] == ' ' || z[-1] == '\t' || z[-1] == '\r' || z[-1] == '\n')) {
        *--z = '\0';
    }
    return s;
}

/* Splits line at commas in place; returns the number of fields (at most max). */
static size_t split(char *line, char **fields, size_t max)
{
    size_t n = 0;
    char *s = line;
    for (;;) {
        char *comma = strchr(s, ',');
        if (comma != NULL) {
            *comma = '\0';
        }
        if (n < max) {
            fields[n] = trim(s);
        }
        ++n;
        if (comma == NULL) {
            return n;
        }
        s = comma + 1;
    }
}

static int load_profile(const char *path, profile_t *pr, FILE *err)
{
    memset(pr, 0, sizeof *pr);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        fprintf(err, "%s: cannot open profile: %s\n", path, strerror(errno));
        return -1;
    }
    char line[1024];
    int lineno = 0;
    int map[C_COUNT + 8];   /* file column -> C_* */
    size_t ncols = 0;
    int rc = 0;
    while (fgets(line, sizeof line, f) != NULL) {
        ++lineno;
        if (strchr(line, '\n') == NULL && !feof(f)) {
            fprintf(err, "%s:%d: line too long (more than %zu characters)\n", path, lineno, sizeof line - 2u);
            rc = -1;
            break;
        }
        char *s = trim(line);
        if (*s == '\0' || *s == '#') {
            continue;
        }
        char *fields[C_COUNT + 8];
        const size_t nf = split(s, fields, C_COUNT + 8);
        if (ncols == 0) {   /* header */
            if (nf > C_COUNT) {
                fprintf(err, "%s:%d: %zu columns in the header; at most %d are known\n", path, lineno, nf, C_COUNT);
                rc = -1;
                break;
            }
            for (size_t i = 0; i < nf && rc == 0; ++i) {
                int c = -1;
                for (int k = 0; k < C_COUNT; ++k) {
                    if (strcmp(fields[i], col_names[k]) == 0) {
                        c = k;
                    }
                }
                if (c < 0) {
                    fprintf(err, "%s:%d: unknown column '%s' (known: t_s, pressure_kPa, speed_in_rpm, "
                                 "speed_out_rpm, drive_torque_Nm, load_torque_Nm, oil_temp_C)\n",
                            path, lineno, fields[i]);
                    rc = -1;
                } else if (pr->has[c]) {
                    fprintf(err, "%s:%d: column '%s' appears twice\n", path, lineno, fields[i]);
                    rc = -1;
                } else {
                    pr->has[c] = true;
                    map[i] = c;
                }
            }
            if (rc == 0 && (!pr->has[C_T] || !pr->has[C_P])) {
                fprintf(err, "%s:%d: the header needs the columns t_s and pressure_kPa\n", path, lineno);
                rc = -1;
            }
            if (rc != 0) {
                break;
            }
            ncols = nf;
            continue;
        }
        if (nf != ncols) {
            fprintf(err, "%s:%d: %zu fields, the header has %zu\n", path, lineno, nf, ncols);
            rc = -1;
            break;
        }
        row_t r;
        memset(&r, 0, sizeof r);
        for (size_t i = 0; i < nf && rc == 0; ++i) {
            const int c = map[i];
            char *end = NULL;
            errno = 0;
            const double d = strtod(fields[i], &end);
            if (end == fields[i] || *end != '\0' || errno == ERANGE || !isfinite(d)) {
                fprintf(err, "%s:%d: %s: bad number '%s'\n", path, lineno, col_names[c], fields[i]);
                rc = -1;
            } else if (d < col_min[c] || d > col_max[c]) {
                fprintf(err, "%s:%d: %s: %s is out of range [%g, %g]\n", path, lineno, col_names[c], fields[i],
                        col_min[c], col_max[c]);
                rc = -1;
            } else {
                r.v[c] = d;
            }
        }
        if (rc == 0 && pr->n > 0 && !(r.v[C_T] > pr->rows[pr->n - 1u].v[C_T])) {
            fprintf(err, "%s:%d: t_s %s does not increase (previous row: %g)\n", path, lineno, fields[0],
                    pr->rows[pr->n - 1u].v[C_T]);
            rc = -1;
        }
        if (rc != 0) {
            break;
        }
        if (pr->n == pr->cap) {
            const size_t cap = pr->cap ? pr->cap * 2u : 256u;
            row_t *nr = realloc(pr->rows, cap * sizeof *nr);
            if (nr == NULL) {
                fprintf(err, "%s:%d: out of memory\n", path, lineno);
                rc = -1;
                break;
            }
            pr->rows = nr;
            pr->cap = cap;
        }
        pr->rows[pr->n++] = r;
    }
    if (rc == 0 && ferror(f)) {
        fprintf(err, "%s: read error\n", path);
        rc = -1;
    }
    if (rc == 0 && ncols == 0) {
        fprintf(err, "%s:%d: empty profile (no header row)\n", path, lineno);
        rc = -1;
    }
    if (rc == 0 && pr->n == 0) {
        fprintf(err, "%s:%d: the profile has a header but no data rows\n", path, lineno);
        rc = -1;
    }
    fclose(f);
    if (rc != 0) {
        free(pr->rows);
        pr->rows = NULL;
    }
    return rc;
}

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

static const char trace_header[] =
    "t_s,pressure_kPa,force_N,state,speed_in_rpm,speed_out_rpm,slip_rpm,mu,torque_Nm,heat_W,energy_J,"
    "temp_C,temp_max_C,pressure_cmd_kPa,regime,energy_engagement_J,oil_temp_C\n";

static size_t format_row(char *buf, double t_s, double cmd_kPa, const wc_out_t *o)
{
    char *p = buf;
    p = put_fixed(p, t_s, 6);
    *p++ = ',';
    p = put_fixed(p, (double)o->pressure_kPa, 3);
    *p++ = ',';
    p = put_fixed(p, (double)o->force_N, 3);
    *p++ = ',';
    *p++ = (char)('0' + (int)o->state);
    *p++ = ',';
    p = put_fixed(p, (double)o->speed_in_rpm, 4);
    *p++ = ',';
    p = put_fixed(p, (double)o->speed_out_rpm, 4);
    *p++ = ',';
    p = put_fixed(p, (double)o->slip_rpm, 4);
    *p++ = ',';
    p = put_fixed(p, (double)o->mu, 6);
    *p++ = ',';
    p = put_fixed(p, (double)o->torque_Nm, 4);
    *p++ = ',';
    p = put_fixed(p, (double)o->heat_W, 3);
    *p++ = ',';
    p = put_fixed(p, (double)o->energy_total_J, 4);
    *p++ = ',';
    p = put_fixed(p, (double)o->temp_C, 5);
    *p++ = ',';
    p = put_fixed(p, (double)o->temp_max_C, 5);
    *p++ = ',';
    p = put_fixed(p, cmd_kPa, 3);
    *p++ = ',';
    *p++ = (char)('0' + (int)o->regime);
    *p++ = ',';
    p = put_fixed(p, (double)o->energy_engagement_J, 4);
    *p++ = ',';
    p = put_fixed(p, (double)o->oil_temp_C, 3);
    *p++ = '\n';
    return (size_t)(p - buf);
}

static void apply_row(ecu_rig_t *rig, const profile_t *pr, const row_t *r, wc_real_t *cmd_kPa)
{
    *cmd_kPa = (wc_real_t)r->v[C_P];
    if (pr->has[C_NIN]) {
        rig->profile_in = true;
        rig->profile_in_rpm = (wc_real_t)r->v[C_NIN];
    }
    if (pr->has[C_NOUT]) {
        rig->profile_out = true;
        rig->profile_out_rpm = (wc_real_t)r->v[C_NOUT];
    }
    if (pr->has[C_TDRIVE]) {
        rig->drive_torque_Nm = (wc_real_t)r->v[C_TDRIVE];
    }
    if (pr->has[C_TLOAD]) {
        rig->load_torque_Nm = (wc_real_t)r->v[C_TLOAD];
    }
    if (pr->has[C_OIL]) {
        rig->oil_temp_C = (wc_real_t)r->v[C_OIL];
    }
}

static double mono_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int ecu_offline_run(const ecu_config_t *cfg, const ecu_offline_opts_t *opts, ecu_offline_result_t *res,
                    FILE *err)
{
    memset(res, 0, sizeof *res);
    const double t_start = mono_s();
    profile_t pr;
    if (load_profile(opts->profile_path, &pr, err) != 0) {
        return ECU_OFFLINE_INPUT;
    }
    const double dt = (double)cfg->sim.dt_s;
    const double end_s = opts->duration_s > 0.0 ? opts->duration_s : pr.rows[pr.n - 1u].v[C_T];
    const uint64_t n_steps = (uint64_t)llround(end_s / dt);
    const uint32_t every = opts->every > 0u ? opts->every : 1u;

    ecu_rig_t *rig = malloc(sizeof *rig);
    if (rig == NULL) {
        fprintf(err, "wetclutch-ecu: out of memory\n");
        free(pr.rows);
        return ECU_OFFLINE_IO;
    }
    wc_field_t bad = WC_FIELD_NONE;
    const wc_status_t st = ecu_rig_init(rig, cfg, &bad);
    if (st != WC_OK) {
        fprintf(err, "%s: %s: %s\n", cfg->path, wc_field_name(bad), wc_status_str(st));
        free(rig);
        free(pr.rows);
        return ECU_OFFLINE_INPUT;
    }

    /* Temporary file beside the output, renamed when complete. */
    const size_t plen = strlen(opts->out_path);
    char *tmp = malloc(plen + 16u);
    if (tmp == NULL) {
        free(rig);
        free(pr.rows);
        return ECU_OFFLINE_IO;
    }
    memcpy(tmp, opts->out_path, plen);
    memcpy(tmp + plen, ".tmp.XXXXXX", 12);
    const int fd = mkstemp(tmp);
    if (fd >= 0) {
        const mode_t um = umask(0);   /* mkstemp makes 0600; give the trace the usual 0666 & ~umask */
        umask(um);
        (void)fchmod(fd, (mode_t)(0666 & ~um));
    }
    FILE *out = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (out == NULL) {
        fprintf(err, "%s: cannot create the trace: %s\n", opts->out_path, strerror(errno));
        if (fd >= 0) {
            close(fd);
            unlink(tmp);
        }
        free(tmp);
        free(rig);
        free(pr.rows);
        return ECU_OFFLINE_IO;
    }
    static char iobuf[1u << 20];
    setvbuf(out, iobuf, _IOFBF, sizeof iobuf);
    fputs(trace_header, out);

    wc_out_t o;
    memset(&o, 0, sizeof o);
    o.state = WC_STATE_OPEN;
    o.regime = WC_REGIME_HYDRODYNAMIC;
    o.speed_in_rpm = ecu_rig_speed_in_rpm(rig);
    o.speed_out_rpm = ecu_rig_speed_out_rpm(rig);
    o.slip_rpm = o.speed_in_rpm - o.speed_out_rpm;
    o.temp_C = cfg->p.oil.temp_C;
    o.temp_max_C = cfg->p.oil.temp_C;
    o.oil_temp_C = rig->oil_temp_C;

    size_t next_row = 0;
    wc_real_t cmd_kPa = WC_R(0.0);
    /* Rows that apply at t = 0. */
    while (next_row < pr.n && pr.rows[next_row].v[C_T] <= 1e-9 * dt) {
        apply_row(rig, &pr, &pr.rows[next_row], &cmd_kPa);
        ++next_row;
    }
    char line[512];
    size_t len = format_row(line, 0.0, (double)cmd_kPa, &o);
    fwrite(line, 1, len, out);
    res->rows = 1;
    uint32_t until_row = every;
    for (uint64_t k = 1; k <= n_steps; ++k) {
        /* Inputs held over the step from t_{k-1}; rows at t <= t_{k-1} apply. */
        const double t_prev = (double)(k - 1u) * dt;
        while (next_row < pr.n && pr.rows[next_row].v[C_T] <= t_prev + 1e-9 * dt) {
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
    }
    res->steps = n_steps;
    int rc = ECU_OFFLINE_OK;
    if (fflush(out) != 0 || ferror(out)) {
        fprintf(err, "%s: write error: %s\n", tmp, strerror(errno));
        rc = ECU_OFFLINE_IO;
    }
    if (fclose(out) != 0 && rc == ECU_OFFLINE_OK) {
        fprintf(err, "%s: write error: %s\n", tmp, strerror(errno));
        rc = ECU_OFFLINE_IO;
    }
    if (rc == ECU_OFFLINE_OK && rename(tmp, opts->out_path) != 0) {
        fprintf(err, "%s: cannot rename %s to it: %s\n", opts->out_path, tmp, strerror(errno));
        rc = ECU_OFFLINE_IO;
    }
    if (rc != ECU_OFFLINE_OK) {
        unlink(tmp);
    }
    free(tmp);
    free(rig);
    free(pr.rows);
    res->wall_s = mono_s() - t_start;
    return rc;
}
