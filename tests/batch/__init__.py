# A package, so these test modules do not clash with same-named ones elsewhere in tests/.
