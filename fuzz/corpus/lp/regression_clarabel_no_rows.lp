minimise
 o#: [ 4 a ^2 + 1 c * b + 2 b ^2 ] + a - b
st
binary
 c
e b 