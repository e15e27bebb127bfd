/* socketcand raw-mode server: the ECU itself is the socketcand endpoint.
 *
 * Spec "socketcand:HOST:PORT" (HOST empty -> 127.0.0.1, "[::1]:PORT" for IPv6, PORT 0 -> a free
 * port). On open one line "socketcand: listening on HOST:PORT" is logged (log.h) with the bound port.
 *
 * Protocol served (linux-can/socketcand doc/protocol.md), per client:
 *   server "< hi >"; client "< open NAME >" -> "< ok >" (any NAME of 1..16 [A-Za-z0-9_.-]; the ECU
 *   has one bus); client "< rawmode >" -> "< ok >"; then "< frame ID SECS.USECS DATA >" out and
 *   "< send ID DLC B0 .. >" in. Also "< echo >" (echoed), "< bcmmode >" (-> "< ok >", frames stop),
 *   "< send >" in BCM mode. BCM jobs, filters, control and ISO-TP mode are not served: before raw
 *   mode they get "< error ... >", in raw mode they are only counted (python-can parses any
 *   "< error" element as an error frame and fails on text).
 *
 * The bus semantics: every ECU frame goes to every raw-mode client; a frame sent by one client
 * goes to the ECU (recv) and to every other raw-mode client, as on a CAN bus without loopback.
 *
 * Counting (ecu_bus_stats_t):
 *   rx_frames    frames handed to the ECU by recv()
 *   rx_overflow  client frames lost because the ECU did not drain the RX queue (SCD_RXQ_LEN)
 *   tx_frames    ECU frames sent (once per send() call, whatever the number of clients)
 *   tx_dropped   one per (frame, client) not queued because that client's output buffer is full,
 *                plus invalid frames handed to send()
 *   net_garbage  malformed, unknown or unsupported elements, junk between elements, overlong
 *                elements, an element cut by the client's disconnect
 *   net_accepted clients accepted since start; net_clients clients connected now
 *   net_dropped  clients the server closed or lost abnormally: slots full, bad open, handshake
 *                not done in SCD_HANDSHAKE_NS, no write progress for SCD_STALL_NS, a read/write
 *                error, or EOF/reset before `open` or in the middle of an element. A client that
 *                closes (or resets) between elements after `open` has left the bus: not counted.
 *   recoveries   the listening socket failed and was reopened
 *
 * Pitfall handled: python-can's client reads the handshake reply with one recv(256) and compares
 * it to exactly "< ok >". So sockets use TCP_NODELAY, a handshake reply is written alone (a
 * handshake command is only processed when the client's output buffer is empty) and frames
 * queued for a client are held back until SCD_RAW_GRACE_NS after its rawmode "< ok >" went out
 * (held, not lost: a reply to a frame sent right after the handshake still arrives).
 */
/* Needs POSIX.1-2008 (build with -D_POSIX_C_SOURCE=200809L, as mk/ecu.mk does). */
#include "bus.h"
#include "log.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>
#include <arpa/inet.h>

#define SCD_DEFAULT_HOST      "127.0.0.1"
#define SCD_MAX_CLIENTS       16
#define SCD_ELEM_MAX          128                   /* bytes of one element, '<' to '>' */
#define SCD_READ_CHUNK        4096                  /* bytes read per client per service() */
#define SCD_OUT_CAP           32768                 /* per-client output buffer */
#define SCD_SNDBUF            32768                 /* kernel send buffer asked per client */
#define SCD_RXQ_LEN           256                   /* client -> ECU frames */
#define SCD_ACCEPT_PER_CALL   4
#define SCD_MAX_TOKENS        12
#define SCD_HANDSHAKE_NS      (5ULL * 1000000000ULL)
#define SCD_STALL_NS          (3ULL * 1000000000ULL)
#define SCD_RAW_GRACE_NS      (100ULL * 1000000ULL)
#define SCD_RELISTEN_NS       (1ULL * 1000000000ULL)
#define SCD_FRAME_TEXT_MAX    64                    /* "< frame 1FFFFFFF 4294967295.999999 16 hex >" */

#if SCD_RXQ_LEN & (SCD_RXQ_LEN - 1)
#error "SCD_RXQ_LEN must be a power of two"
#endif

typedef enum { MODE_NOBUS, MODE_BCM, MODE_RAW } scd_mode_t;
typedef enum { LEX_IDLE, LEX_IN, LEX_SKIP, LEX_JUNK } scd_lex_t;

typedef struct {
    int fd;                      /* -1: free slot */
    scd_mode_t mode;
    scd_lex_t lex;
    char peer[64];
    uint64_t accepted_ns;
    uint64_t raw_from_ns;        /* frames go out from this time on (MODE_RAW) */
    uint64_t last_progress_ns;   /* last write that moved bytes, or when the buffer became non-empty */
    bool closing;                /* close once the output buffer is flushed (after an error reply) */
    char elem[SCD_ELEM_MAX + 1];
    size_t elem_len;
    char rbuf[SCD_READ_CHUNK];
    size_t rpos, rlen;
    char out[SCD_OUT_CAP];
    size_t out_head, out_len;
    uint32_t frames_in, garbage, dropped_out;
} scd_client_t;

struct ecu_bus {
    int listen_fd;
    struct sockaddr_storage addr;
    socklen_t addr_len;
    char where[80];
    uint64_t relisten_at_ns;
    ecu_frame_t rxq[SCD_RXQ_LEN];
    uint32_t rxq_head, rxq_tail;  /* free-running; count = tail - head */
    ecu_bus_stats_t st;
    scd_client_t cl[SCD_MAX_CLIENTS];
};

static void inc(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        ++*c;
    }
}

static uint64_t mono_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ULL + (uint64_t)ts.tv_nsec;
}

static bool set_nonblock(int fd)
{
    const int fl = fcntl(fd, F_GETFL, 0);
    return fl >= 0 && fcntl(fd, F_SETFL, fl | O_NONBLOCK) == 0;
}

static void addr_text(const struct sockaddr *sa, char *buf, size_t len)
{
    char host[INET6_ADDRSTRLEN] = "?";
    unsigned port = 0;
    if (sa->sa_family == AF_INET) {
        const struct sockaddr_in *in = (const struct sockaddr_in *)(const void *)sa;
        inet_ntop(AF_INET, &in->sin_addr, host, sizeof host);
        port = ntohs(in->sin_port);
        snprintf(buf, len, "%s:%u", host, port);
    } else if (sa->sa_family == AF_INET6) {
        const struct sockaddr_in6 *in6 = (const struct sockaddr_in6 *)(const void *)sa;
        inet_ntop(AF_INET6, &in6->sin6_addr, host, sizeof host);
        port = ntohs(in6->sin6_port);
        snprintf(buf, len, "[%s]:%u", host, port);
    } else {
        snprintf(buf, len, "?");
    }
}

/* ---- listening socket ---- */

static int listen_on(ecu_bus_t *b, char *err, size_t err_len)
{
    const int fd = socket(b->addr.ss_family, SOCK_STREAM, 0);
    if (fd < 0) {
        snprintf(err, err_len, "socketcand: socket: %s", strerror(errno));
        return -1;
    }
    const int one = 1;
    (void)setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(fd, (const struct sockaddr *)&b->addr, b->addr_len) != 0) {
        snprintf(err, err_len, "socketcand: cannot bind %s: %s", b->where, strerror(errno));
        close(fd);
        return -1;
    }
    if (listen(fd, SCD_MAX_CLIENTS) != 0 || !set_nonblock(fd)) {
        snprintf(err, err_len, "socketcand: cannot listen on %s: %s", b->where, strerror(errno));
        close(fd);
        return -1;
    }
    /* Port 0 picks a free port: read back and remember the bound one so a relisten keeps it. */
    struct sockaddr_storage bound;
    socklen_t bound_len = sizeof bound;
    if (getsockname(fd, (struct sockaddr *)&bound, &bound_len) == 0 && bound_len <= sizeof b->addr) {
        memcpy(&b->addr, &bound, bound_len);
        b->addr_len = bound_len;
        addr_text((const struct sockaddr *)&b->addr, b->where, sizeof b->where);
    }
    return fd;
}

/* Splits "HOST:PORT", "[V6]:PORT" or ":PORT". Returns false on a malformed spec. */
static bool split_spec(const char *arg, char *host, size_t host_len, char *port, size_t port_len)
{
    const char *h = arg;
    size_t hl;
    const char *p;
    if (arg[0] == '[') {
        const char *rb = strchr(arg, ']');
        if (rb == NULL || rb[1] != ':') {
            return false;
        }
        h = arg + 1;
        hl = (size_t)(rb - h);
        p = rb + 2;
    } else {
        const char *colon = strrchr(arg, ':');
        if (colon == NULL || strchr(arg, ':') != colon) {
            return false;
        }
        hl = (size_t)(colon - arg);
        p = colon + 1;
    }
    const size_t pl = strlen(p);
    if (hl >= host_len || pl == 0 || pl > 5 || pl >= port_len) {
        return false;
    }
    for (size_t i = 0; i < pl; ++i) {
        if (p[i] < '0' || p[i] > '9') {
            return false;
        }
    }
    if (strtol(p, NULL, 10) > 65535) {
        return false;
    }
    if (hl == 0) {
        snprintf(host, host_len, "%s", SCD_DEFAULT_HOST);
    } else {
        memcpy(host, h, hl);
        host[hl] = '\0';
    }
    memcpy(port, p, pl + 1);
    return true;
}

static int scd_open(ecu_bus_t **bus, const char *arg, char *err, size_t err_len)
{
    char host[256];
    char port[8];
    *bus = NULL;
    if (arg == NULL || !split_spec(arg, host, sizeof host, port, sizeof port)) {
        snprintf(err, err_len, "socketcand spec '%s' is not HOST:PORT (e.g. socketcand:127.0.0.1:29536, port 0..65535)",
                 arg ? arg : "");
        return ECU_BUS_BADSPEC;
    }
    struct addrinfo hints;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
    struct addrinfo *res = NULL;
    const int gai = getaddrinfo(host, port, &hints, &res);
    if (gai != 0 || res == NULL) {
        snprintf(err, err_len, "socketcand: cannot resolve '%s': %s", host, gai_strerror(gai));
        return ECU_BUS_OPENFAIL;
    }
    ecu_bus_t *b = calloc(1, sizeof *b);
    if (b == NULL) {
        freeaddrinfo(res);
        snprintf(err, err_len, "socketcand: out of memory");
        return ECU_BUS_OPENFAIL;
    }
    memcpy(&b->addr, res->ai_addr, res->ai_addrlen);
    b->addr_len = res->ai_addrlen;
    freeaddrinfo(res);
    addr_text((const struct sockaddr *)&b->addr, b->where, sizeof b->where);
    for (size_t i = 0; i < SCD_MAX_CLIENTS; ++i) {
        b->cl[i].fd = -1;
    }
    b->listen_fd = listen_on(b, err, err_len);
    if (b->listen_fd < 0) {
        free(b);
        return ECU_BUS_OPENFAIL;
    }
    b->st.up = true;
    ecu_log("socketcand: listening on %s", b->where);
    *bus = b;
    return ECU_BUS_OK;
}

/* ---- per-client output ---- */

static void client_close(ecu_bus_t *b, scd_client_t *c, bool abnormal, const char *why)
{
    ecu_log("socketcand: client %s %s: %s (frames in %u, garbage %u, frames dropped %u)", c->peer,
            abnormal ? "dropped" : "left", why, c->frames_in, c->garbage, c->dropped_out);
    close(c->fd);
    c->fd = -1;
    if (b->st.net_clients > 0) {
        --b->st.net_clients;
    }
    if (abnormal) {
        inc(&b->st.net_dropped);
    }
}

/* The peer went away (EOF or reset): a fault only if it was mid-element or never opened a bus. */
static void client_gone(ecu_bus_t *b, scd_client_t *c)
{
    if (c->lex == LEX_IN || c->lex == LEX_SKIP) {
        inc(&b->st.net_garbage);
        inc(&c->garbage);
        client_close(b, c, true, "disconnected in the middle of an element");
    } else if (c->mode == MODE_NOBUS) {
        client_close(b, c, true, "disconnected before opening the bus");
    } else {
        client_close(b, c, false, "disconnected");
    }
}

/* One non-blocking write of what is queued. Returns false if the client was closed. */
static bool client_flush(ecu_bus_t *b, scd_client_t *c, uint64_t now_ns)
{
    if (c->mode == MODE_RAW && now_ns < c->raw_from_ns) {
        return true;  /* hold frames until the rawmode "< ok >" has surely been read alone */
    }
    while (c->out_len > 0) {
        const ssize_t n = send(c->fd, c->out + c->out_head, c->out_len, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) {
            c->out_head += (size_t)n;
            c->out_len -= (size_t)n;
            c->last_progress_ns = now_ns;
            if (c->out_len == 0) {
                c->out_head = 0;
            }
            continue;
        }
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
            return true;
        }
        if (n < 0 && (errno == ECONNRESET || errno == EPIPE)) {
            client_gone(b, c);
            return false;
        }
        client_close(b, c, true, n < 0 ? strerror(errno) : "write returned 0");
        return false;
    }
    if (c->closing) {
        client_close(b, c, true, "protocol error");
        return false;
    }
    return true;
}

/* Queues text whole or not at all. */
static bool client_queue(scd_client_t *c, const char *text, size_t len, uint64_t now_ns)
{
    if (c->out_len + len > SCD_OUT_CAP) {
        return false;
    }
    if (c->out_head + c->out_len + len > SCD_OUT_CAP) {
        memmove(c->out, c->out + c->out_head, c->out_len);
        c->out_head = 0;
    }
    if (c->out_len == 0) {
        c->last_progress_ns = now_ns;
    }
    memcpy(c->out + c->out_head + c->out_len, text, len);
    c->out_len += len;
    return true;
}

/* A reply is always written by itself (see the pitfall at the top). */
static bool client_reply(ecu_bus_t *b, scd_client_t *c, const char *text, uint64_t now_ns)
{
    (void)client_queue(c, text, strlen(text), now_ns);
    return client_flush(b, c, now_ns);
}

static size_t format_frame(char *buf, size_t len, const ecu_frame_t *f)
{
    static const char hex[] = "0123456789ABCDEF";
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    int n;
    if (f->extended) {
        n = snprintf(buf, len, "< frame %08lX %lld.%06ld ", (unsigned long)(f->id & 0x1FFFFFFFUL),
                     (long long)ts.tv_sec, (long)(ts.tv_nsec / 1000L));
    } else {
        n = snprintf(buf, len, "< frame %03lX %lld.%06ld ", (unsigned long)(f->id & 0x7FFUL), (long long)ts.tv_sec,
                     (long)(ts.tv_nsec / 1000L));
    }
    if (n < 0 || (size_t)n + 2U * (size_t)f->dlc + 3U > len) {
        return 0;
    }
    size_t k = (size_t)n;
    for (size_t i = 0; i < f->dlc; ++i) {
        buf[k++] = hex[f->data[i] >> 4];
        buf[k++] = hex[f->data[i] & 0x0F];
    }
    /* socketcand writes " >" after the data even for DLC 0; python-can needs that space. */
    buf[k++] = ' ';
    buf[k++] = '>';
    buf[k] = '\0';
    return k;
}

/* Queues a frame for every raw-mode client except `from`, writing at once if flush (ECU frames:
 * low latency); client echoes are written once per client at the end of service(), so a burst
 * of N frames costs one send() per client, not N. Returns the number of clients for which the
 * frame was dropped (buffer full). */
static uint32_t broadcast(ecu_bus_t *b, const ecu_frame_t *f, const scd_client_t *from, bool flush,
                          uint64_t now_ns)
{
    char text[SCD_FRAME_TEXT_MAX];
    size_t len = 0;
    uint32_t dropped = 0;
    for (size_t i = 0; i < SCD_MAX_CLIENTS; ++i) {
        scd_client_t *c = &b->cl[i];
        if (c == from || c->fd < 0 || c->mode != MODE_RAW) {
            continue;
        }
        if (len == 0) {
            len = format_frame(text, sizeof text, f);
            if (len == 0) {
                return 0;
            }
        }
        if (!client_queue(c, text, len, now_ns)) {
            inc(&c->dropped_out);
            inc(&b->st.tx_dropped);
            ++dropped;
            continue;
        }
        if (flush) {
            (void)client_flush(b, c, now_ns);
        }
    }
    return dropped;
}

/* ---- parsing ---- */

static bool parse_hex(const char *t, size_t max_digits, uint32_t *v)
{
    const size_t n = strlen(t);
    if (n == 0 || n > max_digits) {
        return false;
    }
    uint32_t acc = 0;
    for (size_t i = 0; i < n; ++i) {
        const char ch = t[i];
        uint32_t d;
        if (ch >= '0' && ch <= '9') {
            d = (uint32_t)(ch - '0');
        } else if (ch >= 'a' && ch <= 'f') {
            d = (uint32_t)(ch - 'a' + 10);
        } else if (ch >= 'A' && ch <= 'F') {
            d = (uint32_t)(ch - 'A' + 10);
        } else {
            return false;
        }
        acc = (acc << 4) | d;
    }
    *v = acc;
    return true;
}

/* "send ID DLC B.." -> frame. ID: 8 hex digits = extended (socketcand's rule), 1..7 = standard. */
static bool parse_send(char *const tok[], size_t ntok, ecu_frame_t *f)
{
    uint32_t id;
    uint32_t dlc;
    if (ntok < 3 || !parse_hex(tok[1], 8, &id)) {
        return false;
    }
    memset(f, 0, sizeof *f);
    f->extended = strlen(tok[1]) == 8;
    if ((f->extended && id > 0x1FFFFFFFUL) || (!f->extended && id > 0x7FFUL)) {
        return false;
    }
    /* The DLC is decimal in socketcand and hex in python-can: both agree on 0..8. */
    if (!parse_hex(tok[2], 1, &dlc) || dlc > 8 || ntok != 3 + dlc) {
        return false;
    }
    for (size_t i = 0; i < dlc; ++i) {
        uint32_t byte;
        if (!parse_hex(tok[3 + i], 2, &byte)) {
            return false;
        }
        f->data[i] = (uint8_t)byte;
    }
    f->id = id;
    f->dlc = (uint8_t)dlc;
    return true;
}

static bool valid_bus_name(const char *s)
{
    const size_t n = strlen(s);
    if (n == 0 || n > 16) {
        return false;
    }
    for (size_t i = 0; i < n; ++i) {
        const char ch = s[i];
        const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                        ch == '_' || ch == '.' || ch == '-';
        if (!ok) {
            return false;
        }
    }
    return true;
}

static void count_garbage(ecu_bus_t *b, scd_client_t *c)
{
    inc(&b->st.net_garbage);
    inc(&c->garbage);
}

static void client_frame_in(ecu_bus_t *b, scd_client_t *c, const ecu_frame_t *f, uint64_t now_ns)
{
    inc(&c->frames_in);
    if (b->rxq_tail - b->rxq_head < SCD_RXQ_LEN) {
        b->rxq[b->rxq_tail & (SCD_RXQ_LEN - 1)] = *f;
        ++b->rxq_tail;
    } else {
        inc(&b->st.rx_overflow);
    }
    (void)broadcast(b, f, c, false, now_ns);
}

/* Handles one complete element in c->elem. Returns false if the client was closed. */
static bool handle_element(ecu_bus_t *b, scd_client_t *c, uint64_t now_ns)
{
    char *tok[SCD_MAX_TOKENS];
    size_t ntok = 0;
    /* elem is "<...>"; tokenize what is between. */
    c->elem[c->elem_len - 1] = '\0';
    char *p = c->elem + 1;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') {
            ++p;
        }
        if (*p == '\0') {
            break;
        }
        if (ntok == SCD_MAX_TOKENS) {
            count_garbage(b, c);
            return true;
        }
        tok[ntok++] = p;
        while (*p != '\0' && *p != ' ' && *p != '\t' && *p != '\r' && *p != '\n') {
            ++p;
        }
        if (*p != '\0') {
            *p++ = '\0';
        }
    }
    if (ntok == 0) {
        count_garbage(b, c);
        return true;
    }
    const char *cmd = tok[0];
    const bool raw = c->mode == MODE_RAW;

    if (strcmp(cmd, "echo") == 0 && ntok == 1) {
        return client_reply(b, c, "< echo >", now_ns);
    }
    if (c->mode == MODE_NOBUS) {
        if (strcmp(cmd, "open") == 0 && ntok == 2 && valid_bus_name(tok[1])) {
            c->mode = MODE_BCM;
            ecu_log("socketcand: client %s opened bus '%s'", c->peer, tok[1]);
            return client_reply(b, c, "< ok >", now_ns);
        }
        count_garbage(b, c);
        if (strcmp(cmd, "open") == 0) {
            c->closing = true;  /* socketcand ends the connection when open fails */
            return client_reply(b, c, "< error could not open bus >", now_ns);
        }
        return client_reply(b, c, "< error unknown command >", now_ns);
    }
    if (strcmp(cmd, "send") == 0) {
        ecu_frame_t f;
        if (parse_send(tok, ntok, &f)) {
            client_frame_in(b, c, &f, now_ns);
        } else {
            count_garbage(b, c);
        }
        return true;
    }
    if (strcmp(cmd, "rawmode") == 0 && ntok == 1) {
        c->mode = MODE_RAW;
        c->raw_from_ns = 0;
        const bool alive = client_reply(b, c, "< ok >", now_ns);
        c->raw_from_ns = now_ns + SCD_RAW_GRACE_NS;
        return alive;
    }
    if (strcmp(cmd, "bcmmode") == 0 && ntok == 1) {
        c->mode = MODE_BCM;
        return client_reply(b, c, "< ok >", now_ns);
    }
    count_garbage(b, c);
    return raw ? true : client_reply(b, c, "< error unknown command >", now_ns);
}

/* Feeds bytes from rbuf to the element lexer. Stops early after a reply outside raw mode so
 * that the next handshake reply is never written behind another one. */
static bool client_parse(ecu_bus_t *b, scd_client_t *c, uint64_t now_ns)
{
    while (c->rpos < c->rlen) {
        if (c->mode != MODE_RAW && c->out_len > 0) {
            return true;
        }
        const char ch = c->rbuf[c->rpos++];
        const bool space = ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n';
        switch (c->lex) {
        case LEX_IDLE:
        case LEX_JUNK:
            if (ch == '<') {
                c->lex = LEX_IN;
                c->elem[0] = '<';
                c->elem_len = 1;
            } else if (!space && c->lex == LEX_IDLE) {
                count_garbage(b, c);  /* one count per run of junk between elements */
                c->lex = LEX_JUNK;
            }
            break;
        case LEX_IN:
            if (ch == '>') {
                c->elem[c->elem_len++] = '>';
                c->lex = LEX_IDLE;
                if (!handle_element(b, c, now_ns)) {
                    return false;
                }
            } else if (ch == '<') {
                count_garbage(b, c);  /* unterminated element; resynchronise here */
                c->elem_len = 1;
            } else if ((!space && (ch < 0x21 || ch > 0x7E)) || c->elem_len >= SCD_ELEM_MAX - 1) {
                count_garbage(b, c);
                c->lex = LEX_SKIP;
            } else {
                c->elem[c->elem_len++] = ch;
            }
            break;
        case LEX_SKIP:
            if (ch == '>') {
                c->lex = LEX_IDLE;
            } else if (ch == '<') {
                c->lex = LEX_IN;
                c->elem[0] = '<';
                c->elem_len = 1;
            }
            break;
        }
    }
    return true;
}

/* Reads at most one chunk and parses it. */
static void client_read(ecu_bus_t *b, scd_client_t *c, uint64_t now_ns)
{
    if (c->rpos < c->rlen) {
        (void)client_parse(b, c, now_ns);
        return;
    }
    const ssize_t n = recv(c->fd, c->rbuf, sizeof c->rbuf, MSG_DONTWAIT);
    if (n > 0) {
        c->rpos = 0;
        c->rlen = (size_t)n;
        (void)client_parse(b, c, now_ns);
        return;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
        return;
    }
    /* A peer closing with frames still unread in its socket sends RST, not FIN: python-can's
     * shutdown() does that every time, so ECONNRESET is an ordinary way to leave. */
    if (n == 0 || errno == ECONNRESET) {
        client_gone(b, c);
        return;
    }
    client_close(b, c, true, strerror(errno));
}

/* ---- accept, service ---- */

static void accept_clients(ecu_bus_t *b, uint64_t now_ns)
{
    for (int k = 0; k < SCD_ACCEPT_PER_CALL && b->listen_fd >= 0; ++k) {
        struct sockaddr_storage sa;
        socklen_t sa_len = sizeof sa;
        const int fd = accept(b->listen_fd, (struct sockaddr *)&sa, &sa_len);
        if (fd < 0) {
            const int e = errno;
            if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR || e == ECONNABORTED || e == EPROTO || e == EPERM ||
                e == EMFILE || e == ENFILE || e == ENOBUFS || e == ENOMEM) {
                return;  /* nothing pending, or a transient shortage: try again next step */
            }
            ecu_log("socketcand: accept on %s failed: %s; reopening", b->where, strerror(e));
            close(b->listen_fd);
            b->listen_fd = -1;
            b->st.up = false;
            b->relisten_at_ns = now_ns + SCD_RELISTEN_NS;
            return;
        }
        inc(&b->st.net_accepted);
        char peer[64];
        addr_text((const struct sockaddr *)&sa, peer, sizeof peer);
        scd_client_t *c = NULL;
        for (size_t i = 0; i < SCD_MAX_CLIENTS && c == NULL; ++i) {
            if (b->cl[i].fd < 0) {
                c = &b->cl[i];
            }
        }
        const int one = 1;
        const int sndbuf = SCD_SNDBUF;
        if (c == NULL || !set_nonblock(fd) || setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one) != 0) {
            if (c == NULL) {
                ecu_log("socketcand: client %s refused: all %d client slots in use", peer,
                        SCD_MAX_CLIENTS);
            } else {
                ecu_log("socketcand: client %s refused: %s", peer, strerror(errno));
            }
            inc(&b->st.net_dropped);
            close(fd);
            continue;
        }
        (void)setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
        memset(c, 0, sizeof *c);
        c->fd = fd;
        c->mode = MODE_NOBUS;
        c->lex = LEX_IDLE;
        c->accepted_ns = now_ns;
        snprintf(c->peer, sizeof c->peer, "%s", peer);
        inc(&b->st.net_clients);
        ecu_log("socketcand: client %s connected (%u connected)", c->peer, b->st.net_clients);
        (void)client_reply(b, c, "< hi >", now_ns);
    }
}

static void scd_service(ecu_bus_t *b, uint64_t now_ns_unused)
{
    (void)now_ns_unused;  /* network timeouts run on the real monotonic clock */
    if (b == NULL) {
        return;
    }
    const uint64_t now_ns = mono_ns();
    if (b->listen_fd < 0 && now_ns >= b->relisten_at_ns) {
        char err[160];
        b->listen_fd = listen_on(b, err, sizeof err);
        if (b->listen_fd >= 0) {
            b->st.up = true;
            inc(&b->st.recoveries);
            ecu_log("socketcand: listening on %s again", b->where);
        } else {
            b->relisten_at_ns = now_ns + SCD_RELISTEN_NS;
        }
    }
    accept_clients(b, now_ns);
    for (size_t i = 0; i < SCD_MAX_CLIENTS; ++i) {
        scd_client_t *c = &b->cl[i];
        if (c->fd < 0 || !client_flush(b, c, now_ns)) {
            continue;
        }
        if (c->mode == MODE_NOBUS && now_ns - c->accepted_ns > SCD_HANDSHAKE_NS) {
            client_close(b, c, true, "no '< open >' within 5 s");
            continue;
        }
        if (c->out_len > 0 && now_ns - c->last_progress_ns > SCD_STALL_NS) {
            client_close(b, c, true, "not reading (no write progress for 3 s)");
            continue;
        }
        client_read(b, c, now_ns);
    }
    for (size_t i = 0; i < SCD_MAX_CLIENTS; ++i) {
        if (b->cl[i].fd >= 0 && b->cl[i].out_len > 0) {
            (void)client_flush(b, &b->cl[i], now_ns);  /* the echoes queued above */
        }
    }
}

static int scd_recv(ecu_bus_t *b, ecu_frame_t *frame)
{
    if (b == NULL || frame == NULL) {
        return ECU_BUS_DOWN;
    }
    if (b->rxq_tail == b->rxq_head) {
        return ECU_BUS_NONE;
    }
    *frame = b->rxq[b->rxq_head & (SCD_RXQ_LEN - 1)];
    ++b->rxq_head;
    inc(&b->st.rx_frames);
    return ECU_BUS_FRAME;
}

static int scd_send(ecu_bus_t *b, const ecu_frame_t *frame)
{
    if (b == NULL || frame == NULL) {
        return ECU_BUS_DOWN;
    }
    const bool bad = frame->dlc > 8 || frame->rtr || (frame->extended && frame->id > 0x1FFFFFFFUL) ||
                     (!frame->extended && frame->id > 0x7FFUL);
    if (bad) {
        inc(&b->st.tx_dropped);
        return ECU_BUS_DROPPED;
    }
    inc(&b->st.tx_frames);
    return broadcast(b, frame, NULL, true, mono_ns()) > 0 ? ECU_BUS_DROPPED : ECU_BUS_OK;
}

static void scd_stats(const ecu_bus_t *b, ecu_bus_stats_t *stats)
{
    if (b == NULL || stats == NULL) {
        return;
    }
    *stats = b->st;
}

static void scd_close(ecu_bus_t *b)
{
    if (b == NULL) {
        return;
    }
    for (size_t i = 0; i < SCD_MAX_CLIENTS; ++i) {
        if (b->cl[i].fd >= 0) {
            close(b->cl[i].fd);
        }
    }
    if (b->listen_fd >= 0) {
        close(b->listen_fd);
    }
    free(b);
}

const ecu_bus_ops_t ecu_bus_socketcand_ops = {
    .scheme = "socketcand",
    .open = scd_open,
    .recv = scd_recv,
    .send = scd_send,
    .service = scd_service,
    .stats = scd_stats,
    .close = scd_close,
};
