uint8 CATEGORY_OBJECT         = 0
uint8 CATEGORY_ROBOT          = 1
uint8 CATEGORY_HUMAN          = 2
uint8 CATEGORY_DYNAMIC_OBJECT = 4
uint8 CATEGORY_STATIC_OBJECT  = 5
uint8 category
