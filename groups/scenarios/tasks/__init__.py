"""Tasks from TOML files run on ARMAR in the world they name (`mcaframe run armar --task
FILE --sim`), with the scenarios' verdict keys."""
