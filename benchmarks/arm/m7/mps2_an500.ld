/* Linker script of the Cortex-M7 benchmark (benchmarks/arm/m7/, issue 13) for QEMU's mps2-an500
   board: code and constants in ZBT SSRAM1 at 0x0 (standing in for flash), data, bss and the
   stack in ZBT SSRAM2/3 at 0x20000000. No heap: there is no heap region, and _sbrk traps. The
   recorded inputs get their own output section (.gust_inputs) so that flash figures can leave
   them out. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(gust_m7_reset)
STACK_SIZE = 64K;

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text .text.*) *(.glue_7) *(.glue_7t) } > FLASH
  .rodata : { *(.rodata .rodata.*) } > FLASH
  .gust_inputs : { KEEP(*(.gust_inputs)) } > FLASH
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH
  .init_array : {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  .data : {
    . = ALIGN(8);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);
  .bss (NOLOAD) : {
    . = ALIGN(8);
    __bss_start = .;
    *(.bss .bss.*) *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  __stack_limit = __stack_top - STACK_SIZE;
  ASSERT(__bss_end <= __stack_limit, "static RAM overlaps the stack")
  /DISCARD/ : { *(.comment) }
}
