# The `ahrs-firmware` package (Architecture: all), from the fw-release tree: the STM32F405 image
# as .elf, .bin and .hex with its linker map and size report in /usr/share/ahrs-firmware, and
# ahrs-flash, which writes it with OpenOCD, st-flash or the STM32 UART bootloader (stm32flash).
set(_fw $<TARGET_FILE_DIR:ahrs-fw>/ahrs-fw)
install(FILES ${_fw}.elf ${_fw}.bin ${_fw}.hex ${_fw}.map ${_fw}.size.txt
        DESTINATION share/ahrs-firmware COMPONENT firmware)
install(PROGRAMS ahrs-flash DESTINATION bin COMPONENT firmware)
install(FILES lintian/ahrs-firmware DESTINATION share/lintian/overrides COMPONENT firmware)
ahrs_man_page(${CMAKE_CURRENT_SOURCE_DIR}/man/ahrs-flash.1 firmware)
ahrs_deb_doc_files(ahrs-firmware firmware)

set(CPACK_COMPONENTS_ALL firmware)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_NAME ahrs-firmware)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_ARCHITECTURE all)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_SECTION embedded)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_RECOMMENDS "openocd | stlink-tools | stm32flash")
# One package per tree: the summary (first line of Description) is the package's own.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "strapdown AHRS sensor board firmware (STM32F405) and flashing helper")
set(CPACK_COMPONENT_FIRMWARE_DESCRIPTION
    "The firmware of the strapdown AHRS sensor board: an STM32F405 that samples\n"
    "accelerometers, gyros and magnetometers through two TI ADS8344 ADCs and\n"
    "streams $GPADC frames over UART and CAN. The image comes as ELF, raw binary\n"
    "and Intel HEX with its linker map and size report. ahrs-flash writes it\n"
    "through an ST-Link (OpenOCD or st-flash) or the STM32 UART bootloader.")
string(JOIN "" CPACK_COMPONENT_FIRMWARE_DESCRIPTION ${CPACK_COMPONENT_FIRMWARE_DESCRIPTION})
