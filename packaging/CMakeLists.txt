# CPack Debian package (filled by the sessions/packaging issue).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/config DESTINATION share/needlesteer)
