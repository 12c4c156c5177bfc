# logger_service
