uint8 NAME_NOT_UNIQUE       = 101
uint8 NAME_INVALID          = 102
uint8 UNSUPPORTED_FORMAT    = 103
uint8 NO_RESOURCE           = 104
uint8 NAMESPACE_INVALID     = 105
uint8 RESOURCE_PARSE_ERROR  = 106
uint8 MISSING_ASSETS        = 107
uint8 UNSUPPORTED_ASSETS    = 108
uint8 INVALID_POSE          = 109
Result result
string entity_name
