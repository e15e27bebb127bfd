#define _DEFAULT_SOURCE
#include "config.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <ini.h>

typedef enum { K_INT, K_REAL, K_ENUM, K_LIST } kind_t;

typedef struct {
    const char *name;
    int value;
} enum_name_t;

static const enum_name_t law_names[] = {{"uniform_wear", WC_LAW_UNIFORM_WEAR},
                                        {"uniform_pressure", WC_LAW_UNIFORM_PRESSURE},
                                        {NULL, 0}};
static const enum_name_t model_names[] = {{"constant", WC_MU_CONSTANT},
                                          {"linear_temp", WC_MU_LINEAR_TEMP},
                                          {"stribeck", WC_MU_STRIBECK},
                                          {"table", WC_MU_TABLE},
                                          {NULL, 0}};
static const enum_name_t rig_names[] = {{"inertia_stop", WC_RIG_INERTIA_STOP},
                                        {"two_inertia", WC_RIG_TWO_INERTIA},
                                        {"speed_controlled", WC_RIG_SPEED_CONTROLLED},
                                        {NULL, 0}};

typedef enum { E_NONE, E_LAW, E_MODEL, E_RIG } enum_id_t;
typedef enum { L_NONE, L_V, L_TEMP, L_MU } list_id_t;

typedef struct {
    const char *section;
    const char *key;
    kind_t kind;
    size_t offset;        /* into ecu_config_t (K_INT: int, K_REAL: wc_real_t) */
    double min, max;      /* closed range unless the matching *_open is set */
    int min_open, max_open;
    int required;         /* a key of issue 3: must be present */
    enum_id_t enum_id;
    list_id_t list_id;
    const char *unit;
} cfg_key_t;

#define OFF(m) offsetof(ecu_config_t, m)
#define REAL(sec, k, m, lo, lo_open, hi, req, unit) {sec, k, K_REAL, OFF(m), lo, hi, lo_open, 0, req, E_NONE, L_NONE, unit}
#define INT(sec, k, m, lo, hi, req) {sec, k, K_INT, OFF(m), lo, hi, 0, 0, req, E_NONE, L_NONE, ""}
#define ENUM(sec, k, e, req) {sec, k, K_ENUM, 0, 0, 0, 0, 0, req, e, L_NONE, ""}
#define LIST(sec, k, l, lo, hi, unit) {sec, k, K_LIST, 0, lo, hi, 0, 0, 0, E_NONE, l, unit}

/* The schema. Ranges here catch plainly wrong numbers with the key's own line; the library's
 * validator (wc_params_validate) then checks the cross-field rules. */
static const cfg_key_t keys[] = {
    INT("clutch", "faces", p.clutch.faces, 1, 64, 1),
    REAL("clutch", "r_inner_m", p.clutch.r_inner_m, 0.0, 1, 1.0, 1, "m"),
    REAL("clutch", "r_outer_m", p.clutch.r_outer_m, 0.0, 1, 1.0, 1, "m"),
    ENUM("clutch", "pressure_law", E_LAW, 1),
    REAL("clutch", "piston_area_m2", p.clutch.piston_area_m2, 0.0, 1, 1.0, 1, "m^2"),
    REAL("clutch", "spring_force_N", p.clutch.spring_force_N, 0.0, 0, 1e6, 1, "N"),
    REAL("clutch", "pressure_lag_s", p.clutch.pressure_lag_s, 0.0, 0, 10.0, 1, "s"),
    REAL("clutch", "lock_slip_rpm", p.clutch.lock_slip_rpm, 0.0, 0, 1000.0, 0, "rpm"),
    REAL("clutch", "max_pressure_kPa", p.clutch.max_pressure_kPa, 0.0, 1, 1e5, 0, "kPa"),
    REAL("clutch", "max_speed_rpm", p.clutch.max_speed_rpm, 0.0, 1, 1e5, 0, "rpm"),

    ENUM("friction", "model", E_MODEL, 1),
    REAL("friction", "mu0", p.friction.mu0, 0.0, 1, 1.0, 1, ""),
    REAL("friction", "k_per_C", p.friction.k_per_C, -0.05, 0, 0.05, 1, "1/degC"),
    REAL("friction", "t_ref_C", p.friction.t_ref_C, -100.0, 0, 500.0, 1, "degC"),
    REAL("friction", "mu_min", p.friction.mu_min, 0.0, 0, 1.0, 1, ""),
    REAL("friction", "mu_static", p.friction.mu_static, 0.0, 1, 1.0, 1, ""),
    REAL("friction", "mu_kinetic", p.friction.mu_kinetic, 0.0, 1, 1.0, 1, ""),
    REAL("friction", "v_stribeck_m_s", p.friction.v_stribeck_m_s, 0.0, 1, 100.0, 1, "m/s"),
    REAL("friction", "delta", p.friction.delta, 0.0, 1, 10.0, 1, ""),
    REAL("friction", "viscous_s_per_m", p.friction.viscous_s_per_m, -0.1, 0, 0.1, 1, "s/m"),
    REAL("friction", "hersey_mixed", p.friction.hersey_mixed, 0.0, 1, 1e6, 0, ""),
    REAL("friction", "hersey_hydro", p.friction.hersey_hydro, 0.0, 1, 1e6, 0, ""),
    LIST("friction", "table_v_m_s", L_V, 0.0, 1000.0, "m/s"),
    LIST("friction", "table_temp_C", L_TEMP, -100.0, 1000.0, "degC"),
    LIST("friction", "table_mu", L_MU, 0.0, 1.0, ""),

    REAL("thermal", "mass_kg", p.thermal.mass_kg, 0.0, 1, 1e4, 1, "kg"),
    REAL("thermal", "cp_J_kgK", p.thermal.cp_J_kgK, 0.0, 1, 1e5, 1, "J/(kg K)"),
    REAL("thermal", "h_W_m2K", p.thermal.h_W_m2K, 0.0, 0, 1e6, 1, "W/(m^2 K)"),
    REAL("thermal", "cool_area_m2", p.thermal.cool_area_m2, 0.0, 0, 100.0, 1, "m^2"),
    INT("thermal", "rings", p.thermal.rings, 0, WC_MAX_RINGS, 1),
    REAL("thermal", "conductivity_W_mK", p.thermal.conductivity_W_mK, 0.0, 0, 1e4, 1, "W/(m K)"),
    REAL("thermal", "thickness_m", p.thermal.thickness_m, 0.0, 0, 1.0, 0, "m"),
    REAL("thermal", "warn_C", p.thermal.warn_C, -50.0, 0, 1000.0, 1, "degC"),
    REAL("thermal", "crit_C", p.thermal.crit_C, -50.0, 0, 1000.0, 1, "degC"),

    REAL("oil", "temp_C", p.oil.temp_C, -40.0, 0, 200.0, 1, "degC"),
    REAL("oil", "drag_gap_m", p.oil.drag_gap_m, 0.0, 0, 0.01, 1, "m"),
    REAL("oil", "walther_a", p.oil.walther_a, 0.0, 1, 100.0, 0, ""),
    REAL("oil", "walther_b", p.oil.walther_b, 0.0, 1, 100.0, 0, ""),
    REAL("oil", "density_kg_m3", p.oil.density_kg_m3, 0.0, 1, 5000.0, 0, "kg/m^3"),

    REAL("wear", "coeff_m3_J", p.wear.coeff_m3_J, 0.0, 0, 1e-6, 0, "m^3/J"),
    REAL("wear", "allowance_m", p.wear.allowance_m, 0.0, 1, 0.1, 0, "m"),

    ENUM("rig", "type", E_RIG, 1),
    REAL("rig", "j_in_kgm2", rig.j_in_kgm2, 0.0, 1, 1e4, 1, "kg m^2"),
    REAL("rig", "j_out_kgm2", rig.j_out_kgm2, 0.0, 1, 1e4, 1, "kg m^2"),
    REAL("rig", "speed_in_rpm", rig.speed_in_rpm, -10000.0, 0, 10000.0, 1, "rpm"),
    REAL("rig", "speed_out_rpm", rig.speed_out_rpm, -10000.0, 0, 10000.0, 0, "rpm"),
    REAL("rig", "spinup_rpm_s", spinup_rpm_s, 0.0, 1, 1e6, 0, "rpm/s"),

    REAL("sim", "dt_s", dt_s, 1e-5, 0, 0.01, 1, "s"),
};
#define N_KEYS (sizeof keys / sizeof keys[0])

typedef char keys_fit_[(N_KEYS <= ECU_CONFIG_MAX_KEYS) ? 1 : -1];

static const char *const sections[] = {"clutch", "friction", "thermal", "oil", "wear", "rig", "sim"};
#define N_SECTIONS (sizeof sections / sizeof sections[0])
#define MAX_ERRORS 32

typedef struct {
    ecu_config_t *c;
    FILE *in;
    FILE *err;
    int line;                       /* line just handed to inih */
    int last_line;
    int section_line[N_SECTIONS];   /* line of each section header, 0 = absent */
    int errors;
} parse_t;

static void report(parse_t *ps, int line, const char *section, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));


static void report(parse_t *ps, int line, const char *section, const char *key, const char *fmt, ...)
{
    ++ps->errors;
    if (ps->err == NULL || ps->errors > MAX_ERRORS) {
        return;
    }
    if (line > 0) {
        fprintf(ps->err, "%s:%d: ", ps->c->path, line);
    } else {
        fprintf(ps->err, "%s: ", ps->c->path);
    }
    if (section != NULL && key != NULL) {
        fprintf(ps->err, "[%s] %s: ", section, key);
    } else if (section != NULL) {
        fprintf(ps->err, "[%s]: ", section);
    }
    va_list ap;
    va_start(ap, fmt);
    vfprintf(ps->err, fmt, ap);
    va_end(ap);
    fputc('\n', ps->err);
}

static int section_index(const char *s)
{
    for (size_t i = 0; i < N_SECTIONS; ++i) {
        if (strcmp(sections[i], s) == 0) {
            return (int)i;
        }
    }
    return -1;
}

/* inih line reader: counts lines and notes section headers so errors can name them. */
static char *reader(char *buf, int size, void *stream)
{
    parse_t *ps = stream;
    char *r = fgets(buf, size, ps->in);
    if (r == NULL) {
        return NULL;
    }
    ++ps->line;
    ps->last_line = ps->line;
    const char *s = buf;
    while (*s == ' ' || *s == '\t') {
        ++s;
    }
    if (*s == '[') {
        const char *end = strchr(s, ']');
        if (end != NULL) {
            char name[64];
            const size_t n = (size_t)(end - s - 1);
            if (n < sizeof name) {
                memcpy(name, s + 1, n);
                name[n] = '\0';
                const int idx = section_index(name);
                if (idx < 0) {
                    report(ps, ps->line, name, NULL, "unknown section (known: clutch, friction, thermal, oil, "
                                                     "wear, rig, sim)");
                } else if (ps->section_line[idx] != 0) {
                    report(ps, ps->line, name, NULL, "duplicate section (first at line %d)",
                           ps->section_line[idx]);
                } else {
                    ps->section_line[idx] = ps->line;
                }
            }
        }
    }
    return r;
}

static int parse_real(const char *v, double *out)
{
    char *end = NULL;
    errno = 0;
    const double d = strtod(v, &end);
    if (end == v || *end != '\0' || errno == ERANGE || !isfinite(d)) {
        return -1;
    }
    *out = d;
    return 0;
}

static int in_range(const cfg_key_t *k, double d)
{
    const int lo_ok = k->min_open ? d > k->min : d >= k->min;
    const int hi_ok = k->max_open ? d < k->max : d <= k->max;
    return lo_ok && hi_ok;
}

static void range_text(const cfg_key_t *k, char *buf, size_t len)
{
    snprintf(buf, len, "%s%g, %g%s", k->min_open ? "(" : "[", k->min, k->max, k->max_open ? ")" : "]");
}

static void set_enum(ecu_config_t *c, enum_id_t e, int v)
{
    switch (e) {
    case E_LAW:   c->p.clutch.pressure_law = (wc_pressure_law_t)v; break;
    case E_MODEL: c->p.friction.model = (wc_friction_model_t)v; break;
    case E_RIG:   c->rig.type = (wc_rig_type_t)v; break;
    case E_NONE:  break;
    }
}

static const enum_name_t *enum_table(enum_id_t e)
{
    switch (e) {
    case E_LAW:   return law_names;
    case E_MODEL: return model_names;
    case E_RIG:   return rig_names;
    case E_NONE:  break;
    }
    return NULL;
}

static int parse_list(parse_t *ps, const cfg_key_t *k, const char *value, const char *section, const char *name)
{
    ecu_config_t *c = ps->c;
    wc_real_t *dst;
    unsigned cap;
    switch (k->list_id) {
    case L_V:    dst = c->table_v_m_s; cap = WC_TABLE_MAX_DIM; break;
    case L_TEMP: dst = c->table_temp_C; cap = WC_TABLE_MAX_DIM; break;
    case L_MU:   dst = c->table_mu; cap = WC_TABLE_MAX_DIM * WC_TABLE_MAX_DIM; break;
    case L_NONE:
    default:     return -1;
    }
    unsigned n = 0;
    const char *s = value;
    char item[64];
    for (;;) {
        const char *comma = strchr(s, ',');
        const size_t len = comma ? (size_t)(comma - s) : strlen(s);
        if (len >= sizeof item) {
            report(ps, ps->line, section, name, "list item %u is too long", n + 1u);
            return -1;
        }
        memcpy(item, s, len);
        item[len] = '\0';
        char *a = item;
        while (isspace((unsigned char)*a)) {
            ++a;
        }
        char *z = a + strlen(a);
        while (z > a && isspace((unsigned char)z[-1])) {
            *--z = '\0';
        }
        double d;
        if (parse_real(a, &d) != 0) {
            report(ps, ps->line, section, name, "bad number '%s' (item %u of a comma-separated list)", a, n + 1u);
            return -1;
        }
        if (d < k->min || d > k->max) {
            report(ps, ps->line, section, name, "item %u out of range: %g (allowed [%g, %g] %s)", n + 1u, d, k->min,
                   k->max, k->unit);
            return -1;
        }
        if (n >= cap) {
            report(ps, ps->line, section, name, "too many values (at most %u)", cap);
            return -1;
        }
        dst[n++] = (wc_real_t)d;
        if (comma == NULL) {
            break;
        }
        s = comma + 1;
    }
    switch (k->list_id) {
    case L_V:    c->table.n_v = (uint16_t)n; break;
    case L_TEMP: c->table.n_temp = (uint16_t)n; break;
    case L_MU:   c->table_mu_n = n; break;
    case L_NONE: break;
    }
    return 0;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    parse_t *ps = user;
    ecu_config_t *c = ps->c;
    if (section_index(section) < 0) {
        if (section[0] == '\0') {
            report(ps, ps->line, NULL, NULL, "key '%s' before any [section]", name);
        }
        return 1;   /* unknown section: reported once at its header */
    }
    const cfg_key_t *k = NULL;
    size_t ki = 0;
    for (ki = 0; ki < N_KEYS; ++ki) {
        /* Keys case-insensitive like configparser's; sections case-sensitive like its. */
        if (strcmp(keys[ki].section, section) == 0 && strcasecmp(keys[ki].key, name) == 0) {
            k = &keys[ki];
            break;
        }
    }
    if (k == NULL) {
        report(ps, ps->line, section, name, "unknown key");
        return 1;
    }
    if (c->key_line[ki] != 0) {
        report(ps, ps->line, section, k->key, "duplicate key (first at line %d)", c->key_line[ki]);
        return 1;
    }
    c->key_line[ki] = ps->line;
    char rtext[64];
    switch (k->kind) {
    case K_REAL: {
        double d;
        if (parse_real(value, &d) != 0) {
            report(ps, ps->line, section, k->key, "bad number '%s'", value);
            return 1;
        }
        if (!in_range(k, d)) {
            range_text(k, rtext, sizeof rtext);
            report(ps, ps->line, section, k->key, "out of range: %s (allowed %s %s)", value, rtext, k->unit);
            return 1;
        }
        wc_real_t *dst = (wc_real_t *)(void *)((char *)c + k->offset);
        *dst = (wc_real_t)d;
        return 1;
    }
    case K_INT: {
        char *end = NULL;
        errno = 0;
        const long v = strtol(value, &end, 10);
        if (end == value || *end != '\0' || errno == ERANGE) {
            report(ps, ps->line, section, k->key, "bad number '%s' (an integer is expected)", value);
            return 1;
        }
        if ((double)v < k->min || (double)v > k->max) {
            report(ps, ps->line, section, k->key, "out of range: %ld (allowed %g..%g)", v, k->min, k->max);
            return 1;
        }
        int *dst = (int *)(void *)((char *)c + k->offset);
        *dst = (int)v;
        return 1;
    }
    case K_ENUM: {
        const enum_name_t *t = enum_table(k->enum_id);
        char known[128] = "";
        for (; t != NULL && t->name != NULL; ++t) {
            if (strcmp(t->name, value) == 0) {
                set_enum(c, k->enum_id, t->value);
                return 1;
            }
            if (known[0] != '\0') {
                strncat(known, "|", sizeof known - strlen(known) - 1u);
            }
            strncat(known, t->name, sizeof known - strlen(known) - 1u);
        }
        report(ps, ps->line, section, k->key, "invalid value '%s' (one of %s)", value, known);
        return 1;
    }
    case K_LIST:
        (void)parse_list(ps, k, value, section, k->key);
        return 1;
    }
    return 1;
}

void ecu_config_defaults(ecu_config_t *c)
{
    memset(c, 0, sizeof *c);
    wc_params_default(&c->p);
    wc_rig_params_default(&c->rig);
    c->dt_s = WC_R(0.001);
    c->spinup_rpm_s = WC_R(3000.0);
    snprintf(c->path, sizeof c->path, "(built-in defaults)");
}

static size_t key_index(const char *section, const char *key)
{
    for (size_t i = 0; i < N_KEYS; ++i) {
        if (strcmp(keys[i].section, section) == 0 && strcmp(keys[i].key, key) == 0) {
            return i;
        }
    }
    return N_KEYS;
}

/* Cross checks the ECU needs beyond the library's, then the library's validator. */
static void validate(parse_t *ps)
{
    ecu_config_t *c = ps->c;
    c->table.v_m_s = c->table_v_m_s;
    c->table.temp_C = c->table_temp_C;
    c->table.mu = c->table_mu;
    c->p.friction.table = NULL;
    if (c->p.friction.model == WC_MU_TABLE) {
        c->p.friction.table = &c->table;
        const size_t iv = key_index("friction", "table_v_m_s");
        const size_t it = key_index("friction", "table_temp_C");
        const size_t im = key_index("friction", "table_mu");
        const int model_line = c->key_line[key_index("friction", "model")];
        const size_t need[3] = {iv, it, im};
        for (size_t i = 0; i < 3; ++i) {
            if (c->key_line[need[i]] == 0) {
                report(ps, model_line, "friction", keys[need[i]].key, "missing (required by model = table)");
                return;
            }
        }
        if (c->table_mu_n != (unsigned)c->table.n_v * c->table.n_temp) {
            report(ps, c->key_line[im], "friction", "table_mu",
                   "has %u values but table_v_m_s x table_temp_C needs %u x %u = %u (row-major by speed)",
                   c->table_mu_n, c->table.n_v, c->table.n_temp, (unsigned)c->table.n_v * c->table.n_temp);
            return;
        }
    }
    wc_field_t bad = WC_FIELD_NONE;
    wc_status_t st = wc_params_validate(&c->p, &bad);
    if (st == WC_OK) {
        st = wc_rig_params_validate(&c->rig, &c->p, &bad);
    }
    if (st == WC_OK) {
        wc_clutch_t probe;   /* dt_s is checked by init */
        st = wc_clutch_init(&probe, &c->p, c->dt_s, &bad);
    }
    if (st != WC_OK) {
        const char *fname = wc_field_name(bad);   /* "section.key" */
        char sec[32] = "", key[48] = "";
        const char *dot = strchr(fname, '.');
        if (dot != NULL && (size_t)(dot - fname) < sizeof sec) {
            memcpy(sec, fname, (size_t)(dot - fname));
            snprintf(key, sizeof key, "%s", dot + 1);
        }
        if (strcmp(fname, "friction.table") == 0) {
            snprintf(key, sizeof key, "table_mu");   /* the table as a whole: name its value list */
        }
        const size_t ki = key_index(sec, key);
        const int line = ki < N_KEYS ? c->key_line[ki] : 0;
        report(ps, line, sec[0] ? sec : NULL, key[0] ? key : NULL, "%s: rejected by the model's parameter check (%s)%s",
               wc_status_str(st), fname, line == 0 ? " (value not set in the file: the built-in default)" : "");
    }
}

int ecu_config_load(ecu_config_t *c, const char *path, FILE *err)
{
    ecu_config_defaults(c);
    snprintf(c->path, sizeof c->path, "%s", path);
    parse_t ps;
    memset(&ps, 0, sizeof ps);
    ps.c = c;
    ps.err = err;
    ps.in = fopen(path, "r");
    if (ps.in == NULL) {
        report(&ps, 0, NULL, NULL, "cannot open: %s", strerror(errno));
        return ps.errors;
    }
    /* Match configparser: no inline comments, no continuation lines. */
    ini_allow_inline_comments = false;
    ini_allow_multiline = false;
    ini_stop_on_first_error = false;
    const int rc = ini_parse_stream(reader, &ps, handler, &ps);
    fclose(ps.in);
    if (rc > 0 && ps.errors == 0) {
        /* inih reports the first line it could not parse; the handler never returns 0. */
        report(&ps, rc, NULL, NULL, "syntax error (expected [section], key = value or a full-line ; or # comment)");
    } else if (rc < 0) {
        report(&ps, 0, NULL, NULL, "read error");
    }
    for (size_t i = 0; i < N_KEYS; ++i) {
        if (keys[i].required && c->key_line[i] == 0) {
            const int si = section_index(keys[i].section);
            const int sl = ps.section_line[si];
            if (sl > 0) {
                report(&ps, sl, keys[i].section, keys[i].key, "missing required key");
            } else {
                report(&ps, ps.last_line, keys[i].section, keys[i].key, "missing required key (no [%s] section)",
                       keys[i].section);
            }
        }
    }
    if (ps.errors == 0) {
        validate(&ps);
    }
    if (ps.errors > MAX_ERRORS && err != NULL) {
        fprintf(err, "%s: %d more problems not shown\n", path, ps.errors - MAX_ERRORS);
    }
    return ps.errors;
}

int ecu_config_validate(ecu_config_t *c, FILE *err)
{
    parse_t ps;
    memset(&ps, 0, sizeof ps);
    ps.c = c;
    ps.err = err;
    validate(&ps);
    return ps.errors;
}
