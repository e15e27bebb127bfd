/* Linker script for QEMU's `-M mps2-an386` (ARM MPS2 FPGA board, AN386 image, Cortex-M4F).
 *
 * Memory map as QEMU models it (hw/arm/mps2.c):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MiB  - code; the Cortex-M4 fetches its vector table at 0
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2/3, 4 MiB - data, bss, stack
 * (plus 16 MiB PSRAM at 0x21000000, unused). The FLASH region is RAM in QEMU, but the image is laid out
 * as on a real MCU: .data is stored after .rodata (LMA) and copied to RAM by Reset_Handler.
 */
ENTRY(Reset_Handler)

MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The main stack (MSP) is a fixed 8 KiB block at the end of .bss (see .stack below): ample for the
 * test image; the library's own worst case is in the size report. */

SECTIONS
{
    .isr_vector :
    {
        . = ALIGN(4);
        KEEP(*(.isr_vector))
        . = ALIGN(4);
    } > FLASH

    .text :
    {
        . = ALIGN(4);
        *(.text .text.* .gnu.linkonce.t.*)
        *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
        . = ALIGN(4);
    } > FLASH

    .rodata :
    {
        . = ALIGN(4);
        *(.rodata .rodata.* .gnu.linkonce.r.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > FLASH

    /* C library init arrays (unused by this firmware, kept so newlib objects link). */
    .init_array :
    {
        PROVIDE_HIDDEN(__init_array_start = .);
        KEEP(*(SORT(.init_array.*)))
        KEEP(*(.init_array))
        PROVIDE_HIDDEN(__init_array_end = .);
    } > FLASH

    .data :
    {
        . = ALIGN(4);
        arm_data_start = .;
        *(.data .data.* .gnu.linkonce.d.*)
        . = ALIGN(4);
        arm_data_end = .;
    } > RAM AT > FLASH
    arm_data_load = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        . = ALIGN(4);
        arm_bss_start = .;
        *(.bss .bss.* .gnu.linkonce.b.*)
        *(COMMON)
        . = ALIGN(4);
        arm_bss_end = .;
    } > RAM

    /* The main stack: a fixed block, so the linker fails if data + stack no longer fit. */
    .stack (NOLOAD) :
    {
        . = ALIGN(8);
        arm_stack_limit = .;
        . = . + 8K;
        . = ALIGN(8);
        arm_stack_top = .;
    } > RAM

    /* newlib expects these even when no heap is used; `end` at the stack limit leaves no heap space. */
    PROVIDE(end = arm_stack_limit);
    PROVIDE(_end = arm_stack_limit);

    /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }
}
