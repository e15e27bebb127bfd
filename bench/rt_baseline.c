/* The machine's own floor for the real-time figures: a loop that does nothing but sleep to absolute
 * 1 ms CLOCK_MONOTONIC deadlines (as the ECU's loop does), measured by the same rt_probe.so.
 * usage: rt_baseline SECONDS */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <time.h>

int main(int argc, char **argv)
{
    const long steps = (argc > 1 ? atol(argv[1]) : 30) * 1000L;
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    for (long i = 0; i < steps; ++i) {
        t.tv_nsec += 1000000L;
        if (t.tv_nsec >= 1000000000L) {
            t.tv_nsec -= 1000000000L;
            t.tv_sec += 1;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL);
    }
    return 0;
}
