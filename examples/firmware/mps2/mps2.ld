/* mps2.ld: the memory of QEMU's MPS2 boards (-M mps2-an386, Cortex-M4; -M mps2-an500, Cortex-M7):
 * 4 MB of code SRAM at 0x00000000 (the vector table at its start, where the core fetches the
 * initial stack pointer and the reset vector) and 4 MB of data SRAM at 0x20000000. */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    DATA (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The stack sits at the top of DATA and grows down (mps2.h paints it to measure how deep a call
 * goes). */
__stack_top = ORIGIN(DATA) + LENGTH(DATA);
__stack_size = 32K;

ENTRY(reset_handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))          /* startup.c: the vector table, first */
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(8);
    } > CODE

    /* Exception-index tables of C library objects built with unwind tables (never used). */
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

    /* Initialised data: loaded after .text (its load address, LMA) and copied to DATA by
     * reset_handler. */
    .data : ALIGN(8)
    {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(8);
        __data_end = .;
    } > DATA AT > CODE
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(8)
    {
        __bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(8);
        __bss_end = .;
    } > DATA

    /* The C library's heap (printf's buffers), between .bss and the stack. */
    end = .;
    __end__ = .;
    __heap_limit = __stack_top - __stack_size;
    __stack_limit = __stack_top - __stack_size;
    ASSERT(end <= __stack_limit, "data, bss and heap overlap the stack")
}
