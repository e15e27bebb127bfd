/* ARM semihosting (bkpt 0xAB) for QEMU: console output and exit with a status.
 * Needs `-semihosting-config enable=on,target=native`; on hardware it needs a debugger attached. */
#ifndef WETCLUTCH_ARM_SEMIHOST_H
#define WETCLUTCH_ARM_SEMIHOST_H

#include <stdint.h>

/* Writes a NUL-terminated string to the host console (SYS_WRITE0). */
void sh_write0(const char *s);
/* Number formatting without stdio. */
void sh_write_u32(uint32_t v);
void sh_write_i32(int32_t v);
void sh_write_hex32(uint32_t v);
/* A float as d.ddddddE+xx (7 significant digits); nan/inf spelled out. */
void sh_write_float(float v);
/* Ends the emulation; QEMU exits with `status` (SYS_EXIT_EXTENDED, ADP_Stopped_ApplicationExit). */
__attribute__((noreturn)) void sh_exit(int status);

#endif
