/* The machine's own floor for the real-time figures: a loop that does nothing but sleep to absolute
 * 1 ms CLOCK_MONOTONIC deadlines (as the ECU's loop does), measured by the same rt_probe.so.
 * usage: rt_baseline SECONDS [TIMER_SLACK_NS]
 * With TIMER_SLACK_NS the thread's timer slack is set first (prctl PR_SET_TIMERSLACK; Linux's default
 * for normal threads is 50 us, which the kernel may add to every wake-up). */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <time.h>

int main(int argc, char **argv)
{
    const long seconds = argc > 1 ? strtol(argv[1], NULL, 10) : 30;
    if (seconds < 1 || seconds > 3600) {
        fprintf(stderr, "usage: rt_baseline SECONDS(1..3600) [TIMER_SLACK_NS]\n");
        return 2;
    }
    const long steps = seconds * 1000L;
    if (argc > 2 && prctl(PR_SET_TIMERSLACK, strtoul(argv[2], NULL, 10), 0UL, 0UL, 0UL) != 0) {
        perror("prctl(PR_SET_TIMERSLACK)");
        return 1;
    }
    struct timespec t;
    if (clock_gettime(CLOCK_MONOTONIC, &t) != 0) {
        perror("clock_gettime");
        return 1;
    }
    for (long i = 0; i < steps; ++i) {
        t.tv_nsec += 1000000L;
        if (t.tv_nsec >= 1000000000L) {
            t.tv_nsec -= 1000000000L;
            t.tv_sec += 1;
        }
        (void)clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL);
    }
    return 0;
}
