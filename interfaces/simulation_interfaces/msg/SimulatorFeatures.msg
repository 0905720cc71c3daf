uint8 SPAWNING                  = 0
uint8 DELETING                  = 1
uint8 NAMED_POSES               = 2
uint8 POSE_BOUNDS               = 3
uint8 ENTITY_TAGS               = 4
uint8 ENTITY_BOUNDS             = 5
uint8 ENTITY_BOUNDS_BOX         = 6
uint8 ENTITY_BOUNDS_CONVEX      = 7
uint8 ENTITY_CATEGORIES         = 8
uint8 SPAWNING_RESOURCE_STRING  = 9
uint8 ENTITY_STATE_GETTING      = 10
uint8 ENTITY_STATE_SETTING      = 11
uint8 ENTITY_INFO_GETTING       = 12
uint8 ENTITY_INFO_SETTING       = 13
uint8 SPAWNABLES                = 14
uint8 SIMULATION_RESET          = 20
uint8 SIMULATION_RESET_TIME     = 21
uint8 SIMULATION_RESET_STATE    = 22
uint8 SIMULATION_RESET_SPAWNED  = 23
uint8 SIMULATION_STATE_GETTING  = 24
uint8 SIMULATION_STATE_SETTING  = 25
uint8 SIMULATION_STATE_PAUSE    = 26
uint8 STEP_SIMULATION_SINGLE    = 31
uint8 STEP_SIMULATION_MULTIPLE  = 32
uint8 STEP_SIMULATION_ACTION    = 33
uint8 WORLD_LOADING             = 40
uint8 WORLD_RESOURCE_STRING     = 41
uint8 WORLD_TAGS                = 42
uint8 WORLD_UNLOADING           = 43
uint8 WORLD_INFO_GETTING        = 44
uint8 AVAILABLE_WORLDS          = 45
uint8 SPAWNING_ENTITIES         = 50
uint16[] features
string[] spawn_formats
string custom_info
