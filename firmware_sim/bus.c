/* Dispatch from a spec string to a bus backend. */
#include "bus.h"

#include <stdio.h>
#include <string.h>

static const ecu_bus_ops_t *const backends[] = {
    &ecu_bus_socketcan_ops,
    &ecu_bus_socketcand_ops,
};

int ecu_bus_open(ecu_bus_handle_t *h, const char *spec, char *err, size_t err_len)
{
    const char *colon = spec ? strchr(spec, ':') : NULL;
    h->ops = NULL;
    h->impl = NULL;
    if (colon == NULL || colon == spec || colon[1] == '\0') {
        snprintf(err, err_len, "bus spec '%s' is not SCHEME:ARG (socketcan:vcan0 or socketcand:127.0.0.1:29536)",
                 spec ? spec : "");
        return ECU_BUS_BADSPEC;
    }
    const size_t scheme_len = (size_t)(colon - spec);
    for (size_t i = 0; i < sizeof backends / sizeof backends[0]; ++i) {
        if (strlen(backends[i]->scheme) == scheme_len && strncmp(spec, backends[i]->scheme, scheme_len) == 0) {
            const int rc = backends[i]->open(&h->impl, colon + 1, err, err_len);
            if (rc == ECU_BUS_OK) {
                h->ops = backends[i];
            }
            return rc;
        }
    }
    snprintf(err, err_len, "unknown bus scheme in '%s' (known: socketcan, socketcand)", spec);
    return ECU_BUS_BADSPEC;
}

int ecu_bus_recv(ecu_bus_handle_t *h, ecu_frame_t *frame) { return h->ops->recv(h->impl, frame); }
int ecu_bus_send(ecu_bus_handle_t *h, const ecu_frame_t *frame) { return h->ops->send(h->impl, frame); }
void ecu_bus_service(ecu_bus_handle_t *h, uint64_t now_ns) { h->ops->service(h->impl, now_ns); }
void ecu_bus_stats(const ecu_bus_handle_t *h, ecu_bus_stats_t *stats) { h->ops->stats(h->impl, stats); }

void ecu_bus_close(ecu_bus_handle_t *h)
{
    if (h->ops != NULL) {
        h->ops->close(h->impl);
    }
    h->ops = NULL;
    h->impl = NULL;
}
