uint8 STATE_STOPPED          = 0
uint8 STATE_PLAYING          = 1
uint8 STATE_PAUSED           = 2
uint8 STATE_QUITTING         = 3
uint8 STATE_NO_WORLD         = 4
uint8 STATE_LOADING_WORLD    = 5
uint8 state
